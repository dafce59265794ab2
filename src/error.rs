//! One error type for the whole crate: a message with its context chain and a kind.
//!
//! Errors carry where they happened (file, mesh/primitive/accessor index, step) so that a user
//! reading the one-line CLI message knows what to fix. Add context on the way up with
//! [`Context::context`] / [`Context::with_context`]; never panic on bad input. The
//! [`ErrorKind`] says whose move it is (fix the input, the file system, the limit or the
//! call), so a front end can map it to its own classes (a Python binding: exception types).

use std::fmt;

/// What went wrong, in the terms a caller acts on. Kept through every [`Error::context`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The input data is invalid or unsupported (a malformed file, an out-of-range index, an
    /// asset the bake cannot serve). The default: most errors are about the input.
    Input,
    /// The operating system refused a file operation (not found, permission denied, disk
    /// full, a rename that failed).
    Io,
    /// A limit refused the work before it started: the memory estimate above the allowed
    /// memory, a file larger than the size cap.
    ResourceLimit,
    /// The request itself is invalid: a bad option value or a combination of options that
    /// cannot hold together (independent of any file).
    Usage,
}

impl ErrorKind {
    /// The lower-case name (`input`, `io`, `resource_limit`, `usage`).
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::Input => "input",
            ErrorKind::Io => "io",
            ErrorKind::ResourceLimit => "resource_limit",
            ErrorKind::Usage => "usage",
        }
    }
}

/// A human-readable error with context, outermost first when displayed, and its kind.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    kind: ErrorKind,
    message: String,
}

/// The crate's result type: [`Error`] unless said otherwise.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A new [`ErrorKind::Input`] error with the given message.
    pub fn new(message: impl Into<String>) -> Self {
        Error::with_kind(ErrorKind::Input, message)
    }

    /// A new error of the given kind.
    pub fn with_kind(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            message: message.into(),
        }
    }

    /// A new [`ErrorKind::Io`] error (a file operation the system refused).
    pub fn io(message: impl Into<String>) -> Self {
        Error::with_kind(ErrorKind::Io, message)
    }

    /// A new [`ErrorKind::ResourceLimit`] error (a limit refused the work).
    pub fn resource_limit(message: impl Into<String>) -> Self {
        Error::with_kind(ErrorKind::ResourceLimit, message)
    }

    /// A new [`ErrorKind::Usage`] error (an invalid option or combination of options).
    pub fn usage(message: impl Into<String>) -> Self {
        Error::with_kind(ErrorKind::Usage, message)
    }

    /// The same error re-classified as `kind` (e.g. an option's parse error, which is
    /// [`ErrorKind::Input`] where it is raised, becomes [`ErrorKind::Usage`] at the flag).
    pub fn into_kind(self, kind: ErrorKind) -> Self {
        Error { kind, ..self }
    }

    /// Wraps this error in an outer context: `"{context}: {self}"`; the kind is kept.
    pub fn context(self, context: impl fmt::Display) -> Self {
        Error {
            kind: self.kind,
            message: format!("{context}: {}", self.message),
        }
    }

    /// What went wrong (see [`ErrorKind`]).
    pub fn kind(&self) -> ErrorKind {
        self.kind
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

/// An I/O failure is [`ErrorKind::Io`]; its message is the system's.
impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::io(e.to_string())
    }
}

/// Malformed JSON is [`ErrorKind::Input`].
impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        Error::new(format!("invalid JSON: {e}"))
    }
}

/// Adds context to any `Result` whose error converts into [`Error`].
pub trait Context<T> {
    /// Prepends `context` to the error's message (kind kept).
    fn context(self, context: impl fmt::Display) -> Result<T>;
    /// [`Context::context`] with the context computed only on error.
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

/// Returns early with a formatted [`Error`] of kind [`ErrorKind::Input`].
#[macro_export]
macro_rules! bail {
    ($($arg:tt)*) => { return Err($crate::error::Error::new(format!($($arg)*))) };
}

/// Returns early with a formatted [`Error`] of kind [`ErrorKind::Usage`] (an invalid option).
#[macro_export]
macro_rules! bail_usage {
    ($($arg:tt)*) => { return Err($crate::error::Error::usage(format!($($arg)*))) };
}

/// Returns early with a formatted [`Error`] of kind [`ErrorKind::Io`].
#[macro_export]
macro_rules! bail_io {
    ($($arg:tt)*) => { return Err($crate::error::Error::io(format!($($arg)*))) };
}

/// Returns early with a formatted [`Error`] of kind [`ErrorKind::ResourceLimit`].
#[macro_export]
macro_rules! bail_limit {
    ($($arg:tt)*) => { return Err($crate::error::Error::resource_limit(format!($($arg)*))) };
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

    #[test]
    fn the_kind_survives_context_and_io_errors_are_io() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let r: std::result::Result<(), _> = Err(io);
        let e = r.context("cannot read file").context("a.glb").unwrap_err();
        assert_eq!(
            (e.kind(), e.to_string().as_str()),
            (ErrorKind::Io, "a.glb: cannot read file: gone")
        );
        let e = Error::usage("--degree must be 2, 3 or 4").context("flags");
        assert_eq!(e.kind(), ErrorKind::Usage);
        assert_eq!(Error::new("x").kind(), ErrorKind::Input);
        let f = || -> Result<()> { bail_limit!("needs {} MiB", 3) };
        assert_eq!(f().unwrap_err().kind(), ErrorKind::ResourceLimit);
        assert_eq!(
            Error::new("x").into_kind(ErrorKind::Usage).kind(),
            ErrorKind::Usage
        );
    }
}
