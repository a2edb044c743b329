//! Error types of the case study.

/// Bad input: arguments, scenario files, values out of range (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A field is out of its domain.
    #[error("{field} = {value}: must be {allowed}")]
    Field {
        /// The TOML path or argument name.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The scenario file could not be parsed (the message names the key).
    #[error("scenario: {0}")]
    Parse(String),
    /// Anything else wrong with the input.
    #[error("{0}")]
    Other(String),
}

impl InputError {
    /// The same error, with the field `from` reported as `to` (for example a
    /// scenario field set from a command-line argument).
    pub fn renamed(self, from: &str, to: &str) -> Self {
        match self {
            Self::Field {
                field,
                value,
                allowed,
            } if field == from => Self::Field {
                field: to.into(),
                value,
                allowed,
            },
            e => e,
        }
    }

    /// A field error with a numeric value.
    pub fn field(field: &str, value: f64, allowed: &str) -> Self {
        Self::Field {
            field: field.to_string(),
            value: format!("{value:?}"),
            allowed: allowed.to_string(),
        }
    }
}
