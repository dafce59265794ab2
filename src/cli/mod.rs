//! Subcommands: argument structs (clap, parsing straight into the library's types) -> one
//! [`curvbake::job`] call -> printed report. No processing here.

pub mod bake;
pub mod batch;
pub mod calibrate;
pub mod out;
pub mod preview;
pub mod shader;
pub mod texture;
pub mod view;

/// `curvbake inspect FILE`: one call to [`curvbake::job::inspect_file`], printed.
pub mod inspect {
    use curvbake::Result;
    use std::path::PathBuf;

    /// The `inspect` flags.
    #[derive(clap::Args, Debug)]
    pub struct InspectArgs {
        /// A .gltf, .glb or .obj file.
        pub file: PathBuf,
        /// Read URIs outside the file's folder (absolute, `..`); network URIs are never fetched.
        #[arg(long)]
        pub allow_external_uris: bool,
    }

    /// Prints the tables.
    pub fn run(a: InspectArgs) -> Result<()> {
        let text = curvbake::job::inspect_file(&a.file, a.allow_external_uris)?;
        super::out::stdout(text.as_bytes());
        Ok(())
    }
}

/// The one-line message of a flag whose value the library's parser refused: the parser's own
/// message when it names the flag (`--pack color:C needs ...`), else prefixed with the flag
/// (and the value, unless the message quotes it); `None` for other command-line errors (clap
/// prints those with the usage).
pub fn value_error_line(e: &clap::Error) -> Option<String> {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if e.kind() != ErrorKind::ValueValidation {
        return None;
    }
    let source = std::error::Error::source(e)?.to_string();
    let context = |k| match e.get(k) {
        Some(ContextValue::String(s)) => s.clone(),
        _ => String::new(),
    };
    let arg = context(ContextKind::InvalidArg);
    let flag = arg.split([' ', '=']).next().unwrap_or("");
    let value = context(ContextKind::InvalidValue);
    let line = if flag.is_empty() || source.starts_with(flag) {
        source
    } else if source.contains(&format!("'{value}'")) {
        format!("{flag}: {source}")
    } else {
        format!("{flag} '{value}': {source}")
    };
    Some(curvbake::error::escape_controls(&line).into_owned())
}
