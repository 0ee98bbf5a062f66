#!/usr/bin/env python3
"""A dense policy's grasps in closed loop, read from `sgrv2 eval --trace` (docs/studies/rotation.md,
section 26): for every episode, where the gripper was when it first closed against the object it
should take, the turn it had made by then against the turn the object needed, and how it ended.

    sgrv2 eval --model models/pick_and_lift_dense --task pick_and_lift --seed 100000 \
        --episodes 50 --heldout 0 --json --trace TRACE.jsonl > EVAL.json
    python3 docs/studies/dense_grasps.py TRACE.jsonl --object block

The turn made is the gripper's yaw at the close less its yaw at the first step; the turn needed is
the object's yaw less that first yaw, folded by `--period` (90 for a cube: the expert grasps it at
any of its faces). The yaw error is their difference, folded. Only the standard library and
`grasp_errors.py` beside it are used.
"""
import argparse
import json
import statistics
from collections import defaultdict

from grasp_errors import folded


def correlation(xs, ys):
    """Pearson's r of two equally long lists (0 when either is constant)."""
    if len(xs) < 2:
        return 0.0
    mx, my = statistics.mean(xs), statistics.mean(ys)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    sxx = sum((x - mx) ** 2 for x in xs)
    syy = sum((y - my) ** 2 for y in ys)
    return sxy / (sxx * syy) ** 0.5 if sxx > 0 and syy > 0 else 0.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("trace", help="the JSON-lines file of `sgrv2 eval --trace`")
    parser.add_argument("--object", required=True, help="the object to grasp (its trace name)")
    parser.add_argument("--period", type=float, default=90.0, help="the object's yaw symmetry")
    args = parser.parse_args()
    episodes = defaultdict(list)
    with open(args.trace) as f:
        for line in f:
            row = json.loads(line)
            episodes[row["seed"]].append(row)
    made, needed, errors, heights, distances = [], [], [], [], []
    succeeded, closed = 0, 0
    for seed, rows in sorted(episodes.items()):
        rows.sort(key=lambda r: r["step"])
        ok = any(r["success"] for r in rows)
        succeeded += ok
        start_yaw = rows[0]["gripper_euler_deg"][2] - 180.0
        before = rows[0]["objects"]
        close = None
        for r in rows:
            if not r["action"]["gripper_open"]:
                close = r
                break
            before = r["objects"]
        if close is None:
            print(f"seed {seed}: never closes, {'success' if ok else 'failure'}")
            continue
        closed += 1
        obj = next(o for o in before if o["name"] == args.object)
        yaw = close["gripper_euler_deg"][2] - 180.0
        turn_made = folded(yaw - start_yaw, 360.0)
        turn_needed = folded(obj["yaw_deg"] - start_yaw, args.period)
        error = folded(turn_made - turn_needed, args.period)
        p, q = close["gripper_position"], obj["position"]
        cm = 100.0 * ((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2) ** 0.5
        height = 100.0 * (p[2] - q[2])
        made.append(turn_made)
        needed.append(turn_needed)
        errors.append(abs(error))
        heights.append(height)
        distances.append(cm)
        blocked = sum(1 for r in rows if r["blocked"])
        print(
            f"seed {seed}: close at step {close['step']}, {cm:.1f} cm from the {args.object}'s "
            f"centre, {height:+.1f} cm above it, turn made {turn_made:+.1f} against "
            f"{turn_needed:+.1f} needed (off {error:+.1f}), {blocked} of {len(rows)} steps "
            f"blocked, {'success' if ok else 'failure'}"
        )
    n = len(episodes)
    print(f"\n{succeeded} of {n} succeeded; {closed} closed on the way")
    if errors:
        within = sum(e <= 8.5 for e in errors)
        print(
            f"at the close: yaw off {statistics.mean(errors):.1f} (mean) / "
            f"{statistics.median(errors):.1f} (median) degrees, {within} of {closed} within 8.5; "
            f"{statistics.median(distances):.1f} cm from the centre and "
            f"{statistics.median(heights):+.1f} cm above it (medians); turn made against needed: "
            f"correlation {correlation(made, needed):+.2f}"
        )


if __name__ == "__main__":
    main()
