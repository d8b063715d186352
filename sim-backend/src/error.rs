//! Typed errors: why a scenario was refused ([`ScenarioError`]) or a step could not run ([`SimError`]).

/// Why a scenario (or a tunnel) was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML or JSON text could not be read (syntax, wrong type, unknown field).
    #[error("scenario: {0}")]
    Parse(String),
    /// A field is outside its allowed range.
    #[error("scenario: {field} = {value} is out of range; allowed {allowed}")]
    OutOfRange {
        /// Dotted path of the field, as written in the scenario file.
        field: String,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A field's value is not one of the known names.
    #[error("scenario: {field} = {value:?} is unknown; known: {known}")]
    UnknownName {
        /// Dotted path of the field.
        field: String,
        /// The name given.
        value: String,
        /// The names that would be accepted.
        known: String,
    },
    /// The tunnel polygon is unusable (too few points, clockwise, repeated points, ...).
    #[error("scenario: tunnel {field}: {reason}")]
    BadTunnel {
        /// Which field or point.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The robot spec inside the scenario is invalid.
    #[error("scenario: {0}")]
    Spec(#[from] stinger_proto::SpecError),
    /// The scenario names a tunnel file, which only [`crate::load::load_scenario`] may read.
    #[error("scenario: tunnel.file = {0:?} needs a file read; use load_scenario(path)")]
    NeedsFile(String),
    /// A `--scenario` value is neither a file nor a built-in name.
    #[error("scenario {name:?}: no such file, and not a built-in scenario; built-ins: {known}")]
    NotFound {
        /// The name or path given.
        name: String,
        /// The built-in names.
        known: String,
    },
    /// A file was refused or could not be read (not a regular file, too large, not text).
    #[error("scenario: {0}")]
    Input(#[from] crate::input::InputFileError),
}

/// Why the simulator refused to start or to step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The scenario is inconsistent with the simulator (e.g. invalid robot spec).
    #[error("simulator: {0}")]
    Scenario(#[from] ScenarioError),
    /// A step or command argument is outside its allowed range.
    #[error("simulator: {field} = {value} is out of range; allowed {allowed}")]
    OutOfRange {
        /// The argument's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
}

/// Checks `lo <= value <= hi` (and finite) for a scenario field.
pub(crate) fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    stinger_proto::range::within(value, lo, hi).map_err(|allowed| ScenarioError::OutOfRange {
        field: field.to_string(),
        value,
        allowed,
    })
}
