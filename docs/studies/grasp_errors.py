#!/usr/bin/env python3
"""A keyframe policy's grasps in closed loop, read from `sgrv2 eval --trace` (docs/studies/rotation.md,
section 22): for every episode, where the policy sent the gripper at the approach and at the grasp
against the object it should take, and how the episode ended.

    sgrv2 eval --model models/put_item_in_drawer --task put_item_in_drawer --seed 777000 \
        --episodes 50 --heldout 0 --json --trace TRACE.jsonl > EVAL.json
    python3 docs/studies/grasp_errors.py TRACE.jsonl --object item

The approach is the first keyframe, the grasp the first one that closes the gripper. An error is the
keyframe's against the object's centre (horizontal, cm) and yaw (degrees), the yaw folded by
`--period` (90 for a cube: the expert grasps it at any of its faces). Only the standard library is
used.
"""
import argparse
import json
import statistics
from collections import defaultdict


def folded(a, period):
    """`a` folded into [-period / 2, period / 2)."""
    return (a + period / 2.0) % period - period / 2.0


def errors(row, obj, period):
    """The keyframe of `row` against `obj`'s place before it: (cm, degrees)."""
    p, q = row["action"]["position"], obj["position"]
    cm = 100.0 * ((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2) ** 0.5
    # A top-down gripper at yaw y reads [180, 0, 180 + y].
    yaw = row["action"]["euler_deg"][2] - 180.0
    return cm, abs(folded(yaw - obj["yaw_deg"], period))


def main():
    cli = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    cli.add_argument("trace")
    cli.add_argument("--object", required=True, help="the scene's name of the object grasped")
    cli.add_argument("--period", type=float, default=90.0)
    args = cli.parse_args()
    episodes = defaultdict(list)
    with open(args.trace) as f:
        for line in f:
            row = json.loads(line)
            episodes[(row["model"], row["seed"])].append(row)
    print("| seed | ended | approach cm / deg | grasp cm / deg |")
    print("|---|---|---|---|")
    groups = defaultdict(list)
    for (_, seed), rows in sorted(episodes.items()):
        rows.sort(key=lambda r: r["step"])
        # The object as it stood before each step: the previous step's record (the first step's
        # scene is the start; nothing has moved it before the grasp).
        def before(k):
            source = rows[k - 1] if k > 0 else rows[0]
            return next(o for o in source["objects"] if o["name"] == args.object)

        approach = errors(rows[0], before(0), args.period)
        grasp_at = next((k for k, r in enumerate(rows) if not r["action"]["gripper_open"]), None)
        grasp = errors(rows[grasp_at], before(grasp_at), args.period) if grasp_at is not None else None
        last = rows[-1]
        ended = "success" if last["success"] else f"step {last['step']}: {last['blocked'] or 'out of steps'}"
        shown = lambda e: "-" if e is None else f"{e[0]:.1f} / {e[1]:.1f}"
        print(f"| {seed} | {ended} | {shown(approach)} | {shown(grasp)} |")
        groups["success" if last["success"] else "failure"].append((approach, grasp))
    print()
    for name, items in sorted(groups.items()):
        med = lambda xs: statistics.median(xs) if xs else float("nan")
        a_deg = [a[1] for a, _ in items]
        g = [g for _, g in items if g is not None]
        print(
            f"{name}: {len(items)} episodes; approach yaw error median {med(a_deg):.1f} deg; "
            f"grasp median {med([x[0] for x in g]):.2f} cm / {med([x[1] for x in g]):.1f} deg, "
            f"largest {max([x[1] for x in g], default=float('nan')):.1f} deg"
        )


if __name__ == "__main__":
    main()
