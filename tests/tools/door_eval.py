#!/usr/bin/python3
"""roomsense_door_eval: doors and open boundaries against rendered rooms with ground truth.

usage: door_eval.py ROOMSENSE DEV_DIR SCORER [--set KEY=VALUE ...] [--out DIR]

Replays every frame directory DEV_DIR/d* (`ROOMSENSE replay DIR --json --labels`), scores it with the
reference scorer SCORER (score.py) and prints, per room: the true doors and boundaries (state, width,
visible fraction; those under half visible are optional, as the scorer has it), what was found and how
it matched (the scorer's rule: same state, centre within max(0.3 m, 0.4 w), width within 35 %), the
width error of each match, false ones, closed doors' recess as the depth measured it, and the pixel
mislabel. Last: F1 for open doors with boundaries, for closed doors, the median width error, false
doors per room on rooms with hard negatives, and the mislabel median.
"""
import argparse, json, os, statistics, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from room_eval import run, score, fmt  # noqa: E402

import numpy as np  # noqa: E402

REQ_VIS = 0.5


def door_ok(p, g):
    if p.get("state", "boundary") != g["state"]:
        return False
    w = float(g["width_m"])
    dist = np.linalg.norm(np.asarray(p["center"], float) - np.asarray(g["center"], float))
    if g["state"] == "boundary":
        return dist <= max(0.6, 0.4 * w)
    return dist <= max(0.3, 0.4 * w) and abs(float(p["width_m"]) - w) <= 0.35 * w


def match(preds, gts):
    cands = []
    for pi, p in enumerate(preds):
        for gi, g in enumerate(gts):
            if door_ok(p, g):
                cands.append((float(np.linalg.norm(np.asarray(p["center"]) - np.asarray(g["center"]))), pi, gi))
    cands.sort()
    used_p, used_g, pairs = set(), set(), []
    for _, pi, gi in cands:
        if pi not in used_p and gi not in used_g:
            used_p.add(pi), used_g.add(gi), pairs.append((pi, gi))
    return pairs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roomsense")
    ap.add_argument("dev_dir")
    ap.add_argument("scorer")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out")
    a = ap.parse_args()
    rooms = sorted(os.path.join(a.dev_dir, d) for d in os.listdir(a.dev_dir)
                   if os.path.isfile(os.path.join(a.dev_dir, d, "scene.json")))
    if not rooms:
        sys.exit("door_eval: no frame directories with scene.json in " + a.dev_dir)
    out = a.out or tempfile.mkdtemp(prefix="door_eval_")
    os.makedirs(out, exist_ok=True)
    pairs = run(a.roomsense, rooms, a.set, out)
    frames, agg = score(a.scorer, pairs, out, "score")
    tally = {"open": [0, 0, 0], "closed": [0, 0, 0]}  # tp fp fn; boundaries count with open
    widths, hard_rooms, hard_false, recess = [], 0, 0, {"true": [], "false": []}
    print("%-6s %-9s %-34s %-40s %-9s %s" % ("room", "type", "truth (state width vis)", "found (state width; match, width err)",
                                            "false", "mislabel"))
    for f, (room, pred, _) in zip(frames, pairs):
        scene = json.load(open(os.path.join(room, "scene.json")))
        with open(pred) as fh:
            p = json.loads(fh.readline())
        r = p.get("room") or {}
        found = list(r.get("doors") or []) + [dict(o, state="boundary") for o in (r.get("openings") or [])]
        truth = list(scene.get("doors", [])) + list(scene.get("open_boundaries", []))
        pr = match(found, truth)
        got = {gi: pi for pi, gi in pr}
        matched_p = {pi for pi, _ in pr}
        for gi, g in enumerate(truth):
            key = "closed" if g["state"] == "closed" else "open"
            if gi in got:
                if g.get("visible_fraction", 0) >= REQ_VIS:  # an optional one found is neither
                    tally[key][0] += 1
                widths.append(abs(found[got[gi]]["width_m"] - g["width_m"]))
            elif g.get("visible_fraction", 0) >= REQ_VIS:
                tally[key][2] += 1
        false = [found[i] for i in range(len(found)) if i not in matched_p]
        for d in false:
            tally["closed" if d["state"] == "closed" else "open"][1] += 1
        for i, d in enumerate(found):
            if d["state"] == "closed" and d.get("recess_m") is not None:
                recess["true" if i in matched_p else "false"].append(d["recess_m"])
        hard = any(x.get("hard_negative") and x.get("visible_fraction", 0) > 0.02 for x in scene.get("furniture", []))
        if hard:
            hard_rooms += 1
            hard_false += len(false)
        t = " ".join("%s %.2f %.2f" % (g["state"][0], g["width_m"], g.get("visible_fraction", 0)) for g in truth) or "-"
        fd = " ".join("%s %.2f%s" % (d["state"][0], d["width_m"],
                                     (" =%.2f" % (d["width_m"] - truth[[gi for pi, gi in pr if pi == i][0]]["width_m"]))
                                     if i in matched_p else "") for i, d in enumerate(found)) or "-"
        print("%-6s %-9s %-34s %-40s %-9s %s" % (f["frame_dir"], scene["room"]["type"] + ("*" if hard else ""), t, fd,
                                                len(false), fmt(f.get("mislabel"), "%.3f")))
    for key in ("open", "closed"):
        tp, fp, fn = tally[key]
        prec = tp / (tp + fp) if tp + fp else None
        rec = tp / (tp + fn) if tp + fn else None
        f1 = 2 * prec * rec / (prec + rec) if prec and rec else (0.0 if prec is not None and rec is not None else None)
        print("%s%s: tp %d fp %d fn %d  precision %s recall %s F1 %s" % (
            key, " doors and boundaries" if key == "open" else " doors", tp, fp, fn, fmt(prec), fmt(rec), fmt(f1)))
    print("width error median %s m over %d matches" % (fmt(statistics.median(widths) if widths else None, "%.3f"), len(widths)))
    print("false doors on rooms with hard negatives (*): %d on %d rooms" % (hard_false, hard_rooms))
    for k in ("true", "false"):
        v = recess[k]
        print("closed doors' recess (%s ones): %s" % (k, " ".join("%.3f" % x for x in v) or "-"))
    print("mislabel median %s max %s" % (fmt(agg["mislabel_median"], "%.3f"), fmt(agg["mislabel_max"], "%.3f")))
    print("AGGREGATE " + json.dumps({k: agg[k] for k in ("doors_open", "doors_closed", "openings", "doors_all", "mislabel_median")
                                     if k in agg}))


if __name__ == "__main__":
    main()
