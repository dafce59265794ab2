#!/usr/bin/env bash
# The main job on a fresh machine: builds curvbake and bakes a bundled asset
# (fixtures/real-meshes/spot.obj) into out/spot.glb with a JSON report, then inspects it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --rust-only
cargo build --locked --release --bin curvbake
mkdir -p out
target/release/curvbake bake fixtures/real-meshes/spot.obj -o out/spot.glb --report out/spot.report.json
target/release/curvbake inspect out/spot.glb
