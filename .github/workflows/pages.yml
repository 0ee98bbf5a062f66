# Publishes the demo page (web/dist, built by scripts/build-site.sh, the build the tests use) to GitHub
# Pages on every push to main: https://sgrv2-web.github.io/sgrv2/
name: Demo page

on:
  push:
    branches: [main]
  workflow_dispatch:

permissions:
  contents: read
  pages: write
  id-token: write

# One deployment at a time; a newer push waits rather than cancelling one in progress.
concurrency:
  group: pages
  cancel-in-progress: false

jobs:
  build:
    runs-on: ubuntu-24.04
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
        with:
          targets: wasm32-unknown-unknown
      # The installed wasm-bindgen-cli and the build folder, keyed by the lockfile: a
      # warm run skips about 25 minutes of compiling. The build does not rely on it.
      - uses: actions/cache@v4
        with:
          path: |
            ~/.cargo/bin/wasm-bindgen
            ~/.cargo/bin/wasm-bindgen-test-runner
            ~/.cache/sgrv2/target
          key: site-${{ runner.os }}-${{ hashFiles('Cargo.lock') }}
          restore-keys: site-${{ runner.os }}-
      - name: Build web/dist
        run: ./scripts/build-site.sh
      - uses: actions/configure-pages@v5
      - uses: actions/upload-pages-artifact@v3
        with:
          path: web/dist

  deploy:
    needs: build
    runs-on: ubuntu-24.04
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
