//! The one writer of the command's text: every print goes through here, so a closed or full
//! stdout or stderr ends the run with exit 1 instead of a panic. The runtime ignores SIGPIPE,
//! so a reader that went away shows up as an `EPIPE` write error, handled like any other.

use std::io::{self, Write};

/// Writes `text` to stdout and flushes it. A reader that went away (`head -1`) ends the run
/// quietly with exit 1; another failure (a full disk) is reported on stderr first.
pub fn stdout(text: &[u8]) {
    let mut out = io::stdout().lock();
    if let Err(e) = out.write_all(text).and_then(|_| out.flush()) {
        if e.kind() != io::ErrorKind::BrokenPipe {
            err_line(format_args!("curvbake: error: cannot write to stdout: {e}"));
        }
        std::process::exit(1);
    }
}

/// Writes one line to stderr. A stderr that cannot take it ends the run with exit 1: nothing
/// else could tell the user what happened.
pub fn err_line(line: std::fmt::Arguments) {
    let mut err = io::stderr().lock();
    if writeln!(err, "{line}").and_then(|_| err.flush()).is_err() {
        std::process::exit(1);
    }
}

/// `eprintln!` through [`err_line`].
macro_rules! eline {
    ($($t:tt)*) => {
        $crate::cli::out::err_line(format_args!($($t)*))
    };
}
pub(crate) use eline;
