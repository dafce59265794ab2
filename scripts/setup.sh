#!/usr/bin/env bash
# Installs everything curvbake's build, demo and tests need on a fresh Debian machine:
#   Debian packages (glslang, Mesa lavapipe/llvmpipe, libusb for open3d), the Rust crates
#   (cargo fetch, locked), the Python venv (.venv, pinned in tests/python/requirements.lock)
#   and the npm packages (tests/node, pinned in package-lock.json).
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

APT_PACKAGES=(glslang-tools mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri libgles2 libusb-1.0-0 libgomp1)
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

log "Python venv (.venv)"
if [[ ! -x .venv/bin/python ]]; then
  python3 -m venv .venv
fi
if ! cmp -s tests/python/requirements.lock .venv/.installed-lock 2>/dev/null; then
  .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.lock
  cp tests/python/requirements.lock .venv/.installed-lock
fi

log "npm packages (tests/node)"
if ! cmp -s tests/node/package-lock.json tests/node/node_modules/.installed-lock 2>/dev/null; then
  (cd tests/node && npm ci --no-audit --no-fund --loglevel=error)
  cp tests/node/package-lock.json tests/node/node_modules/.installed-lock
fi
