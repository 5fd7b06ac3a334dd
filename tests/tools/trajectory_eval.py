#!/usr/bin/python3
"""roomsense_trajectory_eval: the room over a sequence (the fuse stage) and its function, on simulated drives.

usage: trajectory_eval.py ROOMSENSE SCORER CAPTURE [CAPTURE ...] [--set KEY=VALUE ...] [--out DIR]

Each CAPTURE is a frame-directory sequence with ground truth (`roomsense simulate --frames N`). Replays it
(`--json`), scores every frame with the reference scorer SCORER (its plane_ok for walls), and prints per
capture:
  - walls: the true walls seen in at least one frame (visible fraction >= the scorer's 5 %) and how many of
    them the fused room holds at the last frame (by the scorer's plane_ok); false fused walls at the last
    frame; duplicated fused walls (two within 10 cm and 5 degrees) in any frame;
  - dims: for each axis whose two opposite walls have both been seen, the fused extent's error against the
    truth's width or depth at the last frame (null where the fused room has not both walls);
  - the type: at the last frame, whether it changed in the last 10 frames, frames fused, frames that did
    not register.
Last: totals, the share of dims within 5 %, and the per-kind confusion of the last frames' types.
"""
import argparse, collections, json, math, os, subprocess, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from door_eval import load_scorer  # noqa: E402
from function_eval import confusion  # noqa: E402


def angle_deg(a, b):
    na, nb = math.sqrt(sum(x * x for x in a)), math.sqrt(sum(x * x for x in b))
    c = sum(x * y for x, y in zip(a, b)) / (na * nb)
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def extent_along(walls, n_a, n_b):
    """The fused room's extent between the walls facing like truth normals n_a and n_b (opposite), or None."""
    def near(n):
        c = [w for w in walls if angle_deg(w["n"], n) < 15]
        return min(c, key=lambda w: angle_deg(w["n"], n)) if c else None
    a, b = near(n_a), near(n_b)
    return a["d"] + b["d"] if a and b else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roomsense")
    ap.add_argument("scorer")
    ap.add_argument("captures", nargs="+")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out")
    a = ap.parse_args()
    scorer = load_scorer(a.scorer)
    out = a.out or tempfile.mkdtemp(prefix="trajectory_eval_")
    os.makedirs(out, exist_ok=True)
    print("%-14s %-9s %-10s %-7s %-6s %-5s %-22s %-9s %-6s %-6s %s" % (
        "capture", "kind", "last type", "conf", "stable", "fused", "walls kept/seen false", "dup", "unreg", "odo",
        "dims error (axis: rel err)"))
    totals = collections.Counter()
    dims_errors, last_types = [], []
    for cap in a.captures:
        name = os.path.basename(os.path.normpath(cap))
        pred = os.path.join(out, name + ".jsonl")
        cmd = [a.roomsense, "replay", cap, "--json", pred] + sum((["--set", s] for s in a.set), [])
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit("trajectory_eval: %s failed: %s" % (" ".join(cmd), r.stderr.strip()[-300:]))
        with open(pred) as fh:
            lines = [json.loads(l) for l in fh if l.strip()]
        frames = sorted(d for d in os.listdir(cap) if d.isdigit() and len(d) == 6)
        if len(frames) != len(lines):
            sys.exit("trajectory_eval: %s: %d frame directories, %d JSON lines" % (cap, len(frames), len(lines)))
        seen = set()
        axis_seen = {"width": False, "depth": False}
        dup_frames = 0
        for k, (fdir, line) in enumerate(zip(frames, lines)):
            with open(os.path.join(cap, fdir, "scene.json")) as fh:
                scene = json.load(fh)
            vis = {w["id"]: w.get("visible_fraction", 0) for w in scene["walls"]}
            seen |= {i for i, v in vis.items() if v >= scorer.STRUCT_MIN_VIS}
            walls = (line.get("room") or {}).get("walls", [])
            for i in range(len(walls)):
                for j in range(i + 1, len(walls)):
                    ang, off = scorer.plane_err(walls[i], walls[j])
                    if ang <= 5 and off <= 0.10:
                        dup_frames += 1
        # Both walls of an axis seen at some frame: wall_1/wall_3 bound the width (x), wall_0/wall_2 the depth (y).
        axis_seen["width"] = {"wall_1", "wall_3"} <= seen
        axis_seen["depth"] = {"wall_0", "wall_2"} <= seen
        last_scene = scene
        last = lines[-1].get("room") or {}
        walls = last.get("walls", [])
        truth = {w["id"]: w for w in last_scene["walls"]}
        kept = [t for t in seen if any(scorer.plane_ok(w, truth[t]) for w in walls)]
        false = [w for w in walls if not any(scorer.plane_ok(w, t) for t in truth.values())]
        dims = []
        for axis, (wa, wb), true_m in (("width", ("wall_1", "wall_3"), last_scene["room"]["width_m"]),
                                       ("depth", ("wall_0", "wall_2"), last_scene["room"]["depth_m"])):
            if not axis_seen[axis]:
                continue
            e = extent_along(walls, truth[wa]["n"], truth[wb]["n"])
            rel = None if e is None else abs(e - true_m) / true_m
            dims.append("%s: %s" % (axis, "-" if rel is None else "%.3f" % rel))
            dims_errors.append(rel)
        types = [(l.get("room") or {}).get("type", "unknown") for l in lines]
        kind = last_scene["room"]["type"]
        stable = len(set(types[-10:])) == 1
        fuse = lines[-1].get("fuse") or {}
        print("%-14s %-9s %-10s %-7.2f %-6s %-5s %-22s %-9d %-6s %-6s %s" % (
            name, kind, types[-1], last.get("type_conf", 0), "yes" if stable else "no", last.get("frames_fused", "-"),
            "%d/%d %d" % (len(kept), len(seen), len(false)), dup_frames, fuse.get("unregistered", "-"),
            "yes" if fuse.get("odometry") else "no", ", ".join(dims) or "-"))
        totals["captures"] += 1
        totals["seen"] += len(seen)
        totals["kept"] += len(kept)
        totals["false"] += len(false)
        totals["dup"] += dup_frames
        totals["right"] += types[-1] == kind
        totals["stable"] += stable
        last_types.append((kind, types[-1]))
    n = totals["captures"]
    within = [e for e in dims_errors if e is not None and e <= 0.05]
    print("\nwalls seen kept at the last frame: %d of %d; false walls at the last frame: %d; frames with a duplicate: %d" % (
        totals["kept"], totals["seen"], totals["false"], totals["dup"]))
    print("dims (axes with both walls seen): %d; within 5 %%: %d; fused room lacks a wall: %d" % (
        len(dims_errors), len(within), sum(e is None for e in dims_errors)))
    print("type right at the last frame: %d of %d (%.2f); unchanged over the last 10 frames: %d of %d\n" % (
        totals["right"], n, totals["right"] / n, totals["stable"], n))
    confusion(last_types)


if __name__ == "__main__":
    main()
