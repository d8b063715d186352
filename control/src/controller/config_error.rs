//! [`ConfigError`]: why a controller configuration was refused. A leaf: each part of the
//! configuration checks its own fields with it.

/// Why a configuration (or a command argument) was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A field is outside its allowed range.
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Dotted name of the field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The TOML text could not be read.
    #[error("controller configuration: {0}")]
    Parse(String),
}
