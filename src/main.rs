//! The `curvbake` command: argument parsing plus one library call per subcommand.

mod cli;

use clap::{Parser, Subcommand};
// The binary's module `cli` names library items as `crate::...`: these imports make
// those paths resolve here, so the modules read the same as library code.
use curvbake::{
    bail, bake, curvature, error, files, gltf, inspect, lighting, load, memory, obj, preview,
    shading, Context, Error, Result,
};

#[derive(Parser)]
#[command(
    name = "curvbake",
    version,
    about = "Bake per-vertex mean curvature into glTF; curvature-lighting shader snippets"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
// Parsed once per run: the size of the bake's many flags does not matter.
#[allow(clippy::large_enum_variant)]
enum Command {
    /// Compute curvature and write a glTF with it as a vertex attribute.
    Bake(cli::bake::BakeArgs),
    /// Print meshes, primitives and attributes (with curvature ranges) as a table.
    Inspect(cli::inspect::InspectArgs),
    /// Print a WGSL or GLSL snippet of the curvature lighting model.
    Shader(cli::shader::ShaderArgs),
    /// Fit the lighting parameters per material against ray-traced AO and inscattering.
    Calibrate(cli::calibrate::CalibrateArgs),
    /// Render the paper's Figure 3 and a ray-traced reference to a PNG on the CPU.
    Preview(cli::preview::PreviewArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Bake(args) => cli::bake::run(args),
        Command::Inspect(args) => cli::inspect::run(args),
        Command::Shader(args) => cli::shader::run(args),
        Command::Calibrate(args) => cli::calibrate::run(args),
        Command::Preview(args) => cli::preview::run(args),
    };
    if let Err(e) = result {
        eprintln!("curvbake: error: {e}");
        std::process::exit(1);
    }
}
