//! One error type for the whole crate: a message with its context chain.
//!
//! Errors carry where they happened (file, mesh/primitive/accessor index, step) so that a user
//! reading the one-line CLI message knows what to fix. Add context on the way up with
//! [`Context::context`] / [`Context::with_context`]; never panic on bad input.

use std::fmt;

/// A human-readable error with context, outermost first when displayed.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    message: String,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A new error with the given message.
    pub fn new(message: impl Into<String>) -> Self {
        Error {
            message: message.into(),
        }
    }

    /// Wraps this error in an outer context: `"{context}: {self}"`.
    pub fn context(self, context: impl fmt::Display) -> Self {
        Error {
            message: format!("{context}: {}", self.message),
        }
    }

    /// The full message, context included.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::new(e.to_string())
    }
}

impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        Error::new(format!("invalid JSON: {e}"))
    }
}

/// Adds context to any `Result` whose error converts into [`Error`].
pub trait Context<T> {
    fn context(self, context: impl fmt::Display) -> Result<T>;
    fn with_context<C: fmt::Display, F: FnOnce() -> C>(self, f: F) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl fmt::Display) -> Result<T> {
        self.map_err(|e| e.into().context(context))
    }
    fn with_context<C: fmt::Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

/// Returns early with a formatted [`Error`].
#[macro_export]
macro_rules! bail {
    ($($arg:tt)*) => { return Err($crate::error::Error::new(format!($($arg)*))) };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_is_prepended_outermost_first() {
        let r: Result<()> = Err(Error::new("count 9 exceeds data"));
        let e = r
            .context("accessor 3")
            .context("mesh 0 primitive 1")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "mesh 0 primitive 1: accessor 3: count 9 exceeds data"
        );
    }
}
