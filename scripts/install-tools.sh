#!/usr/bin/env bash
# Installs what the tests need, skipping whatever is already in place: Debian's chromium and
# chromium-driver (headless browser tests) and mesa-vulkan-drivers (native wgpu on the CPU), the
# wasm32 target, wasm-pack, and wasm-bindgen-cli at the exact version of the wasm-bindgen crate in
# Cargo.lock (wasm-pack would otherwise try GitHub).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

# Chromium and its driver for the browser tests; Mesa's Vulkan drivers (lavapipe) for native wgpu.
if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null \
  || ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
  echo "installing chromium, chromium-driver and mesa-vulkan-drivers (apt)"
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq \
    chromium chromium-driver mesa-vulkan-drivers >/dev/null
fi

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi

wasm_pack_version=0.15.1
if ! wasm-pack --version 2>/dev/null | grep -q "$wasm_pack_version"; then
  echo "installing wasm-pack $wasm_pack_version (about 3 minutes)"
  cargo install wasm-pack --version "$wasm_pack_version"
fi

bindgen_version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[^0-9.]/, ""); print; exit }' Cargo.lock)
if [ -z "$bindgen_version" ]; then
  echo "error: no wasm-bindgen in Cargo.lock" >&2
  exit 1
fi
if ! wasm-bindgen --version 2>/dev/null | grep -q " $bindgen_version\$"; then
  echo "installing wasm-bindgen-cli $bindgen_version (about 6 minutes)"
  # Without --locked: the locked build fails on a webpki-roots pin (reference/toolchain.md).
  cargo install wasm-bindgen-cli --version "$bindgen_version"
fi
echo "tools: $(chromium --version), $(wasm-pack --version), $(wasm-bindgen --version)"
