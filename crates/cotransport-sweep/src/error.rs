//! The one error type of the crate: a field (or file) and what is wrong with it.

use cotransport_sim::SimError;

/// Errors from reading a sweep, running it, or writing and merging its outputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A field has a bad value, or a file cannot be used; `field` is the field's path in the
    /// sweep file (`vary[2].low`), an option (`--shard`) or a file's path.
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the field, option or file.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl SweepError {
    /// A [`SweepError::Invalid`] for `field`.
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

    /// An I/O failure on `path`.
    pub fn io(path: &std::path::Path, what: &str, e: impl std::fmt::Display) -> Self {
        Self::invalid(path.display().to_string(), format!("cannot be {what}: {e}"))
    }
}

impl From<SimError> for SweepError {
    fn from(e: SimError) -> Self {
        Self::invalid(e.field(), e.reason())
    }
}
