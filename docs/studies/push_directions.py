#!/usr/bin/env python3
"""slide_block_to_color_target: closed-loop success against how far each episode's push direction
is from the nearest push of the training demonstrations (docs/studies/rotation.md, section 21).

    sgrv2 generate --task slide_block_to_color_target --episodes 5 --seed 0 --out TRAIN
    sgrv2 generate --task slide_block_to_color_target --episodes 50 --seed 777000 --out FRESH
    sgrv2 eval --model MODEL --task slide_block_to_color_target --seed 777000 --episodes 50 \
        --heldout 0 --json > EVAL.json
    python3 docs/studies/push_directions.py TRAIN FRESH EVAL.json [--sgrv2 PATH] [--yaw DEGREES]

The push is keyframe 1 (behind the block) to keyframe 2 (at the target), read with `sgrv2 inspect
--json`; `--yaw` is the training's yaw perturbation, whose range around each training push counts
as covered. Only the standard library is used.
"""
import argparse
import json
import math
import subprocess
from pathlib import Path

TASK = "slide_block_to_color_target"


def pushes(sgrv2, root, first_seed):
    """Seed -> push direction in degrees, for every episode under `root`."""
    episodes = Path(root) / TASK / "variation0" / "episodes"
    out = {}
    for k in range(len(list(episodes.glob("episode*")))):
        report = json.loads(subprocess.check_output([sgrv2, "inspect", "--json", str(episodes / f"episode{k}")]))
        start, end = (report["keyframes"][i]["action"]["position"] for i in (1, 2))
        out[first_seed + k] = math.degrees(math.atan2(end[1] - start[1], end[0] - start[0]))
    return out


def apart(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


def main():
    cli = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    cli.add_argument("train")
    cli.add_argument("fresh")
    cli.add_argument("eval_json")
    cli.add_argument("--sgrv2", default="sgrv2")
    cli.add_argument("--yaw", type=float, default=45.0)
    args = cli.parse_args()
    episodes = json.load(open(args.eval_json))["policies"][0]["closed_loop"]["episodes"]
    success = {e["seed"]: e["success"] for e in episodes}
    train = pushes(args.sgrv2, args.train, 0)
    fresh = pushes(args.sgrv2, args.fresh, min(success))
    print("training pushes (degrees):", ", ".join(f"{d:.0f}" for d in train.values()))
    nearest = {s: min(apart(d, t) for t in train.values()) for s, d in fresh.items()}
    print("| nearest training push | episodes | successes |\n|---|---:|---:|")
    edges = [0, 15, 30, args.yaw, 60, 90, 180.01]
    for lo, hi in zip(edges, edges[1:]):
        seeds = [s for s, n in nearest.items() if lo <= n < hi]
        if seeds:
            print(f"| {lo:.0f}-{min(hi, 180):.0f} degrees | {len(seeds)} | {sum(success[s] for s in seeds)} |")
    covered = [s for s, n in nearest.items() if n <= args.yaw]
    print(f"within the +-{args.yaw:.0f} degree perturbation of a training push: {len(covered)} of {len(nearest)} episodes, "
          f"{sum(success[s] for s in covered)} successes; outside: {sum(success[s] for s in nearest if s not in covered)} "
          f"of {len(nearest) - len(covered)}")


if __name__ == "__main__":
    main()
