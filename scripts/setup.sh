#!/usr/bin/env bash
# Installs everything curvbake's build, demo and tests need on a fresh Debian machine:
#   Debian packages (glslang, Mesa lavapipe/llvmpipe, libusb for open3d, chromium for the
#   browser test), the Rust crates (cargo fetch, locked), the Python venv (.venv, pinned in
#   tests/python/requirements.lock), Blender's bpy venv (.venv-bpy, pinned in
#   tests/python/requirements-bpy.lock), the Python package's venv (.venv-py, pinned in
#   crates/python/requirements.lock) and the npm packages (tests/node, pinned in
#   package-lock.json; playwright-core drives Debian's chromium and downloads no browser).
# Usage: scripts/setup.sh [--rust-only]
# Idempotent: steps whose result is already present are skipped. Fails loudly on any error.
set -euo pipefail
cd "$(dirname "$0")/.."

log() { printf '\n== setup: %s\n' "$*" >&2; }

log "Rust crates"
cargo fetch --locked

log "Rust gate tools (rustfmt, clippy)"
for c in rustfmt clippy; do
  sub=${c/rustfmt/fmt}
  if ! cargo "$sub" --version >/dev/null 2>&1; then
    command -v rustup >/dev/null || { echo "setup: cargo $sub missing and no rustup to add it" >&2; exit 1; }
    rustup component add "$c"
  fi
done

[[ "${1:-}" == "--rust-only" ]] && exit 0

# chromium: Debian's build (bookworm-security), not version-pinned: Debian replaces superseded
# security builds in the archive, so an exact pin would stop installing; the major version is
# checked below instead (tested: 156.0.8078.149-1~deb12u1).
APT_PACKAGES=(glslang-tools mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri libgles2 libusb-1.0-0 libgomp1 chromium)
CHROMIUM_MIN_MAJOR=150
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  log "Debian packages: ${missing[*]}"
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
command -v glslangValidator >/dev/null || { echo "setup: glslangValidator missing after install" >&2; exit 1; }
chromium_version=$(/usr/bin/chromium --version 2>/dev/null | grep -oE '[0-9]+(\.[0-9]+){3}' | head -1)
[[ -n "$chromium_version" && "${chromium_version%%.*}" -ge $CHROMIUM_MIN_MAJOR ]] \
  || { echo "setup: /usr/bin/chromium missing or older than $CHROMIUM_MIN_MAJOR (got '$chromium_version')" >&2; exit 1; }

log "Python venv (.venv)"
if [[ ! -x .venv/bin/python ]]; then
  python3 -m venv .venv
fi
if ! cmp -s tests/python/requirements.lock .venv/.installed-lock 2>/dev/null; then
  .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.lock
  cp tests/python/requirements.lock .venv/.installed-lock
fi

log "bpy venv (.venv-bpy)"
if [[ ! -x .venv-bpy/bin/python ]]; then
  python3 -m venv .venv-bpy
fi
if ! cmp -s tests/python/requirements-bpy.lock .venv-bpy/.installed-lock 2>/dev/null; then
  .venv-bpy/bin/pip install -q --disable-pip-version-check -r tests/python/requirements-bpy.lock
  cp tests/python/requirements-bpy.lock .venv-bpy/.installed-lock
fi
.venv-bpy/bin/python -c "import bpy" || { echo "setup: bpy does not import in .venv-bpy" >&2; exit 1; }

log "Python package venv (.venv-py)"
# The curvbake Python package's own venv (crates/python): maturin, numpy, ray, trimesh, pytest,
# pinned in crates/python/requirements.lock (ray's pins differ from .venv's, so it is separate).
if [[ ! -x .venv-py/bin/python ]]; then
  python3 -m venv .venv-py
fi
if ! cmp -s crates/python/requirements.lock .venv-py/.installed-lock 2>/dev/null; then
  .venv-py/bin/pip install -q --disable-pip-version-check -r crates/python/requirements.lock
  cp crates/python/requirements.lock .venv-py/.installed-lock
fi

log "npm packages (tests/node)"
if ! cmp -s tests/node/package-lock.json tests/node/node_modules/.installed-lock 2>/dev/null; then
  (cd tests/node && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
  cp tests/node/package-lock.json tests/node/node_modules/.installed-lock
fi
