//! Why a plan request was refused before any planning, and the range check that says so.

/// Why a request was refused before any planning (bad input never panics).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A number is outside its allowed range (or not finite).
    #[error("plan request: {field} = {value} is out of range; allowed {allowed}")]
    OutOfRange {
        /// Dotted name of the field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The cross-section polygon is unusable.
    #[error("plan request: section polygon {0}")]
    BadSection(String),
    /// The robot spec is invalid.
    #[error("plan request: {0}")]
    Spec(#[from] stinger_proto::SpecError),
}

pub(crate) fn range(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), PlanError> {
    stinger_proto::range::within(value, lo, hi).map_err(|allowed| PlanError::OutOfRange {
        field,
        value,
        allowed,
    })
}
