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

echo "== cargo test" >&2
cargo test --locked --release --lib --bins --tests

echo "== release binary for the external-tool tests" >&2
cargo build --locked --release --bin curvbake
export CURVBAKE_BIN="$PWD/target/release/curvbake"

if compgen -G "tests/node/*.test.mjs" >/dev/null; then
  echo "== node tests" >&2
  (cd tests/node && node --test ./*.test.mjs)
fi

if compgen -G "tests/python/test_*.py" >/dev/null; then
  echo "== python tests" >&2
  .venv/bin/python -m pytest -q tests/python
fi
echo "== all tests passed" >&2
