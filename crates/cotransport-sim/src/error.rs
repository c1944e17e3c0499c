//! The one error type of missions and their outputs: a field and why it is refused.

/// Errors from setting up or running a mission.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A field has a bad value; `field` is its path (`agents[2].vehicle`).
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the field.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl SimError {
    /// An [`SimError::Invalid`] for `field`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The field the error names.
    pub fn field(&self) -> &str {
        match self {
            Self::Invalid { field, .. } => field,
        }
    }

    /// Why.
    pub fn reason(&self) -> &str {
        match self {
            Self::Invalid { reason, .. } => reason,
        }
    }

    /// An I/O failure on `path`: "`path`: cannot be `what`: `e`".
    pub fn io(path: &std::path::Path, what: &str, e: impl std::fmt::Display) -> Self {
        Self::invalid(path.display().to_string(), format!("cannot be {what}: {e}"))
    }
}
