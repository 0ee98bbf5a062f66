#!/usr/bin/env bash
# Builds the demo page as a static site in web/dist (relative paths only: host the folder as it is):
#   pkg/        the wasm (cargo, release; wasm-bindgen; then npm binaryen's wasm-opt -O1) and its JS glue
#   data/       every shipped model, one sample episode per task (zip), manifest.json (`sgrv2 site`)
#   *.html/js/css from web/site, and a .gz beside each compressible file for servers that use them.
# Installs what it needs on a fresh machine (scripts/install-tools.sh --site, npm packages in web/).
# The tests (scripts/test-all.sh) and the Pages workflow (.github/workflows/pages.yml) both build with it.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-${XDG_CACHE_HOME:-${HOME:-/tmp}/.cache}/sgrv2/target}"
export PATH="${CARGO_HOME:-${HOME:-/root}/.cargo}/bin:$PATH"
start=$SECONDS
step() { printf '\n=== site: %s (at %ds)\n' "$1" "$((SECONDS - start))"; }

step "tools"
"$root/scripts/install-tools.sh" --site
if [ ! -x web/node_modules/.bin/wasm-opt ] || [ web/package-lock.json -nt web/node_modules/.package-lock.json ]; then
  (cd web && npm ci --no-audit --no-fund)
fi

step "the sgrv2 tool (native, release)"
# The same features as the test build (scripts/test-all.sh), so the two share one build of the burn stack.
cargo build --workspace --features sgrv2/cli --release --bins

dist="$root/web/dist"
rm -rf "$dist"
mkdir -p "$dist/pkg"

step "models, sample episodes, manifest"
"$CARGO_TARGET_DIR/release/sgrv2" site --out "$dist/data"

step "wasm (cargo, release, then wasm-bindgen)"
# The release profile the wasm tests use too, so they share one build; wasm-opt drops its line tables.
# NOTE: cargo and wasm-bindgen themselves, not `wasm-pack build` (the same two steps): the site then
# needs no wasm-pack, whose install is 3 of a fresh machine's first-run minutes (the tests still use
# `wasm-pack test`).
cargo build -p sgrv2-web --lib --release --target wasm32-unknown-unknown
rm -rf web/pkg
wasm-bindgen "$CARGO_TARGET_DIR/wasm32-unknown-unknown/release/sgrv2_web.wasm" \
  --target web --out-dir web/pkg --no-typescript
# NOTE: -O1, not -Oz: npm's binaryen runs as JavaScript (one thread). Here -O1 took 86 s and gave 22 MB
# (4.5 MB gzip) from 34 MB; -Oz on the same module ran for more than 7 minutes.
step "wasm-opt -O1"
web/node_modules/.bin/wasm-opt -O1 --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
  --enable-reference-types --enable-multivalue --enable-mutable-globals \
  web/pkg/sgrv2_web_bg.wasm -o "$dist/pkg/sgrv2_web_bg.wasm"
cp web/pkg/sgrv2_web.js "$dist/pkg/"
if [ -d web/pkg/snippets ]; then cp -r web/pkg/snippets "$dist/pkg/"; fi
cp web/site/* "$dist/"

find "$dist" -type f \( -name '*.wasm' -o -name '*.js' -o -name '*.json' -o -name '*.css' -o -name '*.html' -o -name '*.safetensors' \) \
  -exec gzip -9 -k -f {} \;

step "done: $dist"
size() { awk -v b="$(stat -c %s "$1")" -v f="${1#"$dist"/}" 'BEGIN { printf "%8.2f MB  %s\n", b / 1e6, f }'; }
size "$dist/pkg/sgrv2_web_bg.wasm"
size "$dist/pkg/sgrv2_web_bg.wasm.gz"
echo "$(du -sh "$dist" | cut -f1) in all"
