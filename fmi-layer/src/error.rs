//! Typed results: a model's or the layer's refusal carries the FMI status it
//! returns, so the status follows from the type, never from the message's text.

use crate::ffi::Status;

/// Why a call did not succeed, with the FMI 2.0 status it returns (section 2.1.3).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelError {
    /// `fmi2Discard`: this step could not be completed; the instance is as it was
    /// before it, and a master may restore a saved state and retry (e.g. with a
    /// smaller step: FMI 2.0 section 4.2.3). The contact plant's unstable steps.
    Discard(String),
    /// `fmi2Error`: the call was refused or failed; the instance keeps the state
    /// it had before the call, or (a failed step) enters the error state.
    Error(String),
    /// `fmi2Fatal`: the model's computations are irreparably corrupted.
    Fatal(String),
}

impl ModelError {
    /// The status this error returns.
    pub fn status(&self) -> Status {
        match self {
            Self::Discard(_) => Status::Discard,
            Self::Error(_) => Status::Error,
            Self::Fatal(_) => Status::Fatal,
        }
    }

    /// The message logged with it.
    pub fn message(&self) -> &str {
        match self {
            Self::Discard(m) | Self::Error(m) | Self::Fatal(m) => m,
        }
    }

    /// The same error with its message rewritten by `f` (e.g. prefixed with the call).
    pub fn map_message(self, f: impl FnOnce(String) -> String) -> Self {
        match self {
            Self::Discard(m) => Self::Discard(f(m)),
            Self::Error(m) => Self::Error(f(m)),
            Self::Fatal(m) => Self::Fatal(f(m)),
        }
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for ModelError {}

/// A plain message is an `fmi2Error`: a model's checks (`params.validate()?`).
impl From<String> for ModelError {
    fn from(message: String) -> Self {
        Self::Error(message)
    }
}

impl From<&str> for ModelError {
    fn from(message: &str) -> Self {
        Self::Error(message.to_owned())
    }
}

/// Reads as its message (`e.contains(...)` in tests and tools).
impl std::ops::Deref for ModelError {
    type Target = str;
    fn deref(&self) -> &str {
        self.message()
    }
}

/// The message, for code that reports errors as text (tools, tests).
impl From<ModelError> for String {
    fn from(e: ModelError) -> Self {
        match e {
            ModelError::Discard(m) | ModelError::Error(m) | ModelError::Fatal(m) => m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_status_follows_from_the_variant() {
        let e = ModelError::Discard("fmi2Error: unstable".into());
        assert_eq!(
            (e.status(), e.message()),
            (Status::Discard, "fmi2Error: unstable")
        );
        assert_eq!(ModelError::from("x").status(), Status::Error);
        assert_eq!(ModelError::Fatal("x".into()).status(), Status::Fatal);
        let e = ModelError::Discard("a".into()).map_message(|m| format!("b: {m}"));
        assert_eq!(e, ModelError::Discard("b: a".into()));
    }
}
