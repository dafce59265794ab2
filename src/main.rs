//! The `curvbake` command: argument parsing plus one library call per subcommand.

mod cli;

use cli::out::eline;

use clap::{Parser, Subcommand};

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
    /// Write a self-contained HTML page to tune the curvature lighting of a mesh by eye.
    View(cli::view::ViewArgs),
    /// Rasterise the curvature into the mesh's UV layout: an image in the glTF (and a PNG).
    Texture(cli::texture::TextureArgs),
}

fn main() {
    one_malloc_arena();
    // A value the library's parser refused is reported in its one line, as any other error;
    // other command-line errors get clap's usage text.
    let cli = Cli::try_parse().unwrap_or_else(|e| match cli::value_error_line(&e) {
        Some(line) => {
            eline!("curvbake: error: {line}");
            std::process::exit(1);
        }
        None => e.exit(),
    });
    let result = match cli.command {
        Command::Bake(args) => cli::bake::run(args),
        Command::Inspect(args) => cli::inspect::run(args),
        Command::Shader(args) => cli::shader::run(args),
        Command::Calibrate(args) => cli::calibrate::run(args),
        Command::Preview(args) => cli::preview::run(args),
        Command::View(args) => cli::view::run(args),
        Command::Texture(args) => cli::texture::run(args),
    };
    if let Err(e) = result {
        eline!("curvbake: error: {e}");
        std::process::exit(1);
    }
}

/// Makes every thread allocate from glibc's one main arena (`M_ARENA_MAX` 1), before any
/// thread exists. With an arena per thread, a buffer a pool thread collects and a worker frees
/// goes back to the pool thread's arena, each arena trims its own free top back to the system,
/// and the next file faults its pages in again: a batch of small OBJ files spent a fifth of its
/// CPU time in the kernel that way. One arena reuses what any thread freed (the batch's system
/// time fell by 60 % and its peak RSS did not rise); small blocks still come from the
/// per-thread caches, without the arena's lock. Output does not depend on the allocator.
fn one_malloc_arena() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes the allocator's policy; called before any thread starts.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 1);
    }
}
