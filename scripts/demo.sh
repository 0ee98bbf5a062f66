#!/usr/bin/env bash
# Builds the demo page (scripts/build-site.sh) and serves it on http://127.0.0.1:8080/ (another port:
# `./scripts/demo.sh --port 8081`; 0 picks a free one).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build-site.sh
exec node web/serve.mjs web/dist "$@"
