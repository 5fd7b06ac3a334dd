#!/usr/bin/python3
"""roomsense_door_eval: doors and open boundaries against rendered rooms with ground truth.

usage: door_eval.py ROOMSENSE DEV_DIR SCORER [--set KEY=VALUE ...] [--out DIR]

Replays every frame directory DEV_DIR/d* (`ROOMSENSE replay DIR --json --labels`), scores it with the
reference scorer SCORER (score.py) and prints, per room: the true doors and boundaries (state, width,
visible fraction; those under half visible are optional, as the scorer has it), what was found and how
it matched (the scorer's own door_ok and opening_ok, imported from SCORER), the
width error of each match, false ones, closed doors' recess as the depth measured it, and the pixel
mislabel. Last: F1 for open doors with boundaries, for closed doors, the median width error, false
doors per room on rooms with hard negatives, and the mislabel median.
"""
import argparse, json, os, statistics, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from room_eval import run, score, fmt  # noqa: E402

def load_scorer(path):
    """The reference scorer as a module: its matching rules are the ones used here."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("roomsense_reference_scorer", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def match(scorer, preds, gts):
    """(pred, truth) index pairs by the scorer's rules: doors by door_ok, boundaries by opening_ok."""
    pairs = []
    for boundary, ok in ((False, scorer.door_ok), (True, scorer.opening_ok)):
        p_idx = [i for i, p in enumerate(preds) if (p["state"] == "boundary") == boundary]
        g_idx = [i for i, g in enumerate(gts) if (g["state"] == "boundary") == boundary]
        sub = scorer.greedy_match([preds[i] for i in p_idx], [gts[i] for i in g_idx], ok, scorer.door_cost)
        pairs += [(p_idx[a], g_idx[b]) for a, b in sub]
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
    scorer = load_scorer(a.scorer)
    REQ_VIS = scorer.DOOR_REQ_VIS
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
        pr = match(scorer, found, truth)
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
