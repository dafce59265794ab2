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
    /// The message on one line: control characters (from URIs, names, paths) are escaped,
    /// see [`escape_controls`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&escape_controls(&self.message))
    }
}

/// `s` with every control character written as an escape (`\n`, `\r`, `\t`, otherwise
/// `\u{..}`), and so are the Unicode bidirectional overrides that could reorder a terminal
/// line. Every user-facing message goes through this, so a file name or URI can neither break
/// a message into several lines nor disguise it. Borrowed when nothing needs escaping.
pub fn escape_controls(s: &str) -> std::borrow::Cow<'_, str> {
    let bad = |c: char| {
        c.is_control()
            || matches!(c, '\u{200E}' | '\u{200F}' | '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}')
    };
    if !s.chars().any(bad) {
        return std::borrow::Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if bad(c) => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    std::borrow::Cow::Owned(out)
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
    fn control_characters_are_escaped_on_display() {
        let e = Error::new("URI 'a\nb\r\tc\u{1b}[31m\u{202e}x' not found");
        assert_eq!(
            e.to_string(),
            "URI 'a\\nb\\r\\tc\\u{1b}[31m\\u{202e}x' not found"
        );
        assert!(matches!(
            escape_controls("plain é"),
            std::borrow::Cow::Borrowed(_)
        ));
    }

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
