#!/usr/bin/python3
"""roomsense_function_eval: the room's function (seed 000's rules) against rooms with ground truth.

usage: function_eval.py ROOMSENSE DEV_DIR SCORER [--set KEY=VALUE ...] [--out DIR] [--no-ablation]

Single frames (DEV_DIR/d*): replays each frame directory, scores it with the reference scorer SCORER
(its type_ok), and prints per room the true type, what was said (type, confidence, the rule and the
evidence: extents, closed or lower bound, area, doors and boundaries), whether the seed's cues were in
view (by the truth: both opposite walls of an axis or a door or open boundary at least half visible),
and the guesses beyond each opening against the truth's adjoining spaces. Then the confusion table,
the accuracy (all rooms, and rooms whose cues were in view), and each rule's contribution: the accuracy
with that rule switched off (--set function.rule_X=false).

Sequences: trajectory_eval.py.
"""
import argparse, collections, json, os, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from room_eval import run, score  # noqa: E402

RULES = ["corridor", "hall", "boundary", "single_door", "small_room"]
TYPES = ["hall", "corridor", "kitchen", "dining", "bedroom", "bathroom", "unknown"]


def cues_in_view(scene):
    """Whether the seed's cues (area from opposite walls, doors, open boundaries) are in the frame, by the truth."""
    vis = {w["id"]: w.get("visible_fraction", 0) for w in scene["walls"]}
    opposite = (vis.get("wall_0", 0) >= 0.05 and vis.get("wall_2", 0) >= 0.05) or \
               (vis.get("wall_1", 0) >= 0.05 and vis.get("wall_3", 0) >= 0.05)
    openings = any(d.get("visible_fraction", 0) >= 0.5 for d in scene["doors"] + scene.get("open_boundaries", []))
    return opposite or openings


def confusion(rows):
    """rows: (truth, said). Prints truth down, said across."""
    said_types = TYPES
    print("%-10s" % "truth\\said" + "".join("%9s" % t[:8] for t in said_types))
    table = collections.Counter(rows)
    for t in TYPES[:-1]:
        if not any(r[0] == t for r in rows):
            continue
        print("%-10s" % t + "".join("%9s" % (table[(t, s)] or ".") for s in said_types))


def single_frames(a, scorer):
    rooms = sorted(os.path.join(a.dev_dir, d) for d in os.listdir(a.dev_dir)
                   if os.path.isfile(os.path.join(a.dev_dir, d, "scene.json")))
    if not rooms:
        sys.exit("function_eval: no frame directories with scene.json in " + a.dev_dir)
    out = a.out or tempfile.mkdtemp(prefix="function_eval_")
    os.makedirs(out, exist_ok=True)
    pairs = run(a.roomsense, rooms, a.set, out)
    frames, agg = score(scorer, pairs, out, "score")
    print("%-6s %-9s %-9s %-5s %-12s %-22s %-7s %-6s %-4s %s" % (
        "room", "truth", "said", "conf", "rule", "extent m (closed?)", "area", "doors", "cues", "beyond (said / truth)"))
    rows, cue_rows = [], []
    beyond_ok = beyond_n = 0
    for f, (room, pred, _) in zip(frames, pairs):
        with open(os.path.join(room, "scene.json")) as fh:
            scene = json.load(fh)
        with open(pred) as fh:
            p = json.loads(fh.readline())
        r, fn = p.get("room") or {}, p.get("function") or {}
        ext = fn.get("extent_m", [0, 0])
        closed = [fn.get("extent0_closed"), fn.get("extent1_closed")]
        extent = "%.1f%s x %.1f%s" % (ext[0], "" if closed[0] else "+", ext[1], "" if closed[1] else "+")
        cues = cues_in_view(scene)
        # Beyond: each found opening's guess against the truth's adjoining space behind the same wall
        # side (the nearest true opening by centre).
        truths = scene["doors"] + scene.get("open_boundaries", [])
        adj = {v: s["type"] for s in scene.get("adjoining_spaces", []) for v in s.get("via", [])}
        beyond = []
        for o in r.get("doors", []) + r.get("openings", []):
            if "beyond" not in o or not truths:
                continue
            near = min(truths, key=lambda t: sum((x - y) ** 2 for x, y in zip(o["center"], t["center"])))
            dist = sum((x - y) ** 2 for x, y in zip(o["center"], near["center"])) ** 0.5
            truth_type = adj.get(near["id"], "?") if dist < 0.6 else "none"
            beyond.append("%s/%s" % (o["beyond"]["type"], truth_type))
            if truth_type not in ("?", "none"):
                beyond_n += 1
                beyond_ok += o["beyond"]["type"] == truth_type
        print("%-6s %-9s %-9s %-5.2f %-12s %-22s %-7.1f %-6s %-4s %s" % (
            os.path.basename(room), f["type_gt"], f["type_pred"], r.get("type_conf", 0), fn.get("rule", "-"), extent,
            fn.get("area_m2", 0), "%d+%d" % (fn.get("doors", 0), fn.get("open_boundaries", 0)), "yes" if cues else "no",
            " ".join(beyond) or "-"))
        rows.append((f["type_gt"], f["type_pred"]))
        if cues:
            cue_rows.append((f["type_gt"], f["type_pred"]))
    print()
    confusion(rows)
    acc = sum(t == s for t, s in rows) / len(rows)
    cue_acc = sum(t == s for t, s in cue_rows) / len(cue_rows) if cue_rows else float("nan")
    said = sum(s != "unknown" for _, s in rows)
    print("\ntype accuracy (scorer): %.2f (%d of %d rooms); said (not unknown) in %d, right in %d of those" % (
        agg["type_accuracy"], sum(t == s for t, s in rows), len(rows), said, sum(t == s for t, s in rows)))
    print("rooms whose seed cues are in view: %d, accuracy %.2f" % (len(cue_rows), cue_acc))
    print("beyond openings: %d of %d guesses right (where the truth names the space)" % (beyond_ok, beyond_n))
    if a.no_ablation:
        return
    print("\nrule contributions (accuracy with the rule off; fewer right = the rule carries them):")
    for rule in RULES:
        sub = os.path.join(out, "off_" + rule)
        os.makedirs(sub, exist_ok=True)
        p2 = run(a.roomsense, rooms, a.set + ["function.rule_%s=false" % rule], sub)
        f2, agg2 = score(scorer, p2, sub, "score")
        right = sum(x["type_ok"] for x in f2)
        fired = sum(1 for (room, pred, _) in pairs if json.loads(open(pred).readline()).get("function", {}).get("rule", "").startswith(rule.split("_")[0]))
        print("  %-12s off: %2d right (on: %d); it fired on %d rooms" % (rule, right, sum(t == s for t, s in rows), fired))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roomsense")
    ap.add_argument("dev_dir")
    ap.add_argument("scorer")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out")
    ap.add_argument("--no-ablation", action="store_true")
    a = ap.parse_args()
    single_frames(a, a.scorer)


if __name__ == "__main__":
    main()
