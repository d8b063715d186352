//! Why a campaign file was refused: a leaf the file's checks and the arms' checks share.

/// Why a campaign file was refused (nothing was run).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CampaignError {
    /// The file could not be read or parsed (syntax, wrong type, unknown key).
    #[error("campaign file {path}: {detail}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        detail: String,
    },
    /// A value is wrong; the message names the field, the value and what is allowed.
    #[error("campaign: {field} = {value} is not allowed; {allowed}")]
    Invalid {
        /// The field, dotted (`rules.assign.s1`).
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

/// A field's value refused, with what is allowed.
pub(super) fn invalid(
    field: impl Into<String>,
    value: impl Into<String>,
    allowed: impl Into<String>,
) -> CampaignError {
    CampaignError::Invalid {
        field: field.into(),
        value: value.into(),
        allowed: allowed.into(),
    }
}
