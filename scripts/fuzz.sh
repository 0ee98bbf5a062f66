#!/usr/bin/env bash
# Runs one cargo-fuzz target for a while:
#   scripts/fuzz.sh <low_dim_pickle|depth_png|jpeg|ply|pcd|zip|camera_json|import_scan|torch_checkpoint> [seconds, default 600]
# Seeds come from the real RLBench episode in ../shared (copied to a scratch folder outside the project,
# never into it); the corpus grows in that folder too. Needs cargo-fuzz (`cargo install cargo-fuzz`).
# The machine has only a stable toolchain, so RUSTC_BOOTSTRAP=1 lets cargo fuzz pass its -Z flags.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: scripts/fuzz.sh <low_dim_pickle|depth_png|jpeg|ply|pcd|zip|camera_json|import_scan|torch_checkpoint> [seconds]}
seconds=${2:-600}
work=${SGRV2_FUZZ_DIR:-${TMPDIR:-/tmp}/sgrv2-fuzz}
episode=../shared/rlbench/reach_target/variation0/episodes/episode0
mkdir -p "$work/corpus/$target" "$work/seeds/$target"
case "$target" in
  low_dim_pickle) cp "$episode/low_dim_obs.pkl" "$work/seeds/$target/" ;;
  depth_png)
    for camera in front wrist; do
      cp "$episode/${camera}_depth/0.png" "$work/seeds/$target/${camera}_depth_0.png"
      cp "$episode/${camera}_rgb/0.png" "$work/seeds/$target/${camera}_rgb_0.png"
    done ;;
  # The JPEG decoder starts from the crate's own 4 x 4 test image.
  jpeg) cp crate/src/data/scan/testdata/colour_4x4.jpg "$work/seeds/$target/" ;;
  # The checkpoint reader starts from the authors' S checkpoint in ../shared (a state dict).
  torch_checkpoint) cp ../shared/reference/checkpoints/s_state_dict.pth "$work/seeds/$target/" ;;
  # The scan readers start from libFuzzer's own inputs (there are no sample scans in ../shared).
  ply|pcd|zip|camera_json|import_scan) ;;
  *) echo "unknown target $target" >&2; exit 2 ;;
esac
cd crate
# The checkpoint reader's target needs the network feature (burn: a longer first build).
features=()
if [ "$target" = torch_checkpoint ]; then features=(--features torch); fi
RUSTC_BOOTSTRAP=1 cargo fuzz run "${features[@]}" "$target" "$work/corpus/$target" "$work/seeds/$target" -- \
  -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=4096
