#!/usr/bin/env bash
# Runs every curvbake test on a fresh machine: installs what is needed (scripts/setup.sh),
# then the Rust unit/integration tests, the Node tests (glTF-Validator, three.js, Babylon.js,
# glTF-Transform, gltfpack, the three.js example in Debian's chromium) and the Python tests
# (trimesh, Blender's bpy in .venv-bpy, pymeshlab, open3d, libigl, wgpu/lavapipe, moderngl/llvmpipe).
# Nothing is skipped: a missing tool is a failure.
set -euo pipefail
cd "$(dirname "$0")/.."
export CURVBAKE_REQUIRE_ALL=1   # tests fail (not skip) when a tool or package is missing

scripts/setup.sh

# Gates first: they take seconds to a minute and fail fast, before the long test runs.
echo "== gate: cargo fmt --check" >&2
cargo fmt --all --check
echo "== gate: function length (src/ and crates/*/src/, at most 150 lines)" >&2
python3 scripts/check-fn-length.py --max 150 src crates/*/src
echo "== gate: cargo clippy -D warnings" >&2
cargo clippy --locked --workspace --all-targets -- -D warnings
echo "== gate: cargo doc -D warnings" >&2
RUSTDOCFLAGS=-Dwarnings cargo doc --locked --workspace --no-deps

echo "== cargo test (every workspace crate: the library, crates/bench, crates/shader-eval)" >&2
cargo test --locked --release --workspace --lib --bins --tests

echo "== release binaries for the external-tool tests (the product and the developer bench)" >&2
# Two builds: the product binary without the library's test-support feature, then the bench.
cargo build --locked --release --bin curvbake
cargo build --locked --release -p curvbake-bench
export CURVBAKE_BIN="$PWD/target/release/curvbake"
export CURVBAKE_BENCH_BIN="$PWD/target/release/curvbake-bench"

if compgen -G "tests/node/*.test.mjs" >/dev/null; then
  echo "== node tests" >&2
  (cd tests/node && node --test ./*.test.mjs)
fi

if compgen -G "tests/python/test_*.py" >/dev/null; then
  echo "== python tests" >&2
  .venv/bin/python -m pytest -q tests/python
fi
echo "== all tests passed" >&2
