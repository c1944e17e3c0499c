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
    /// An [`SimError::Invalid`] for `field`, its reason on one line: line breaks and runs of
    /// spaces (a parser's multi-line message, an empty piece of a composed one) become single
    /// spaces, none at either end.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: one_line(&reason.into()),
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

/// `text` on one line: every run of whitespace one space, none at either end.
pub fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::SimError;

    #[test]
    fn reasons_are_one_tidy_line() {
        let e = SimError::invalid("f", "unknown field `x`\n  expected `a`  \n");
        assert_eq!(e.to_string(), "f: unknown field `x` expected `a`");
    }
}
