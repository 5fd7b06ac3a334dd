#!/usr/bin/python3
"""roomsense_room_eval: the room from one frame against rendered rooms with ground truth.

usage: room_eval.py ROOMSENSE DEV_DIR SCORER [--set KEY=VALUE ...] [--compare KEY=VALUE] [--out DIR]
       room_eval.py ROOMSENSE DEV_DIR SCORER --plane-fits [--set ...]

Replays every frame directory DEV_DIR/d* with `ROOMSENSE replay DIR --json --labels`, scores the
predictions with the reference scorer SCORER (score.py) and prints one line per room and the totals:
walls (tp/fp/fn, precision, recall, median angle error), floor and ceiling found, height error, pixel
mislabel. --compare KEY=VALUE runs everything a second time with that override (e.g.
planes.fitter=ransac) and prints both, with the ratio of mislabelled pixels. --out keeps the outputs.
--plane-fits judges the plane fits alone, seed 000's comparison: on the same surface regions (the
planes stage's cells, planes.png), the IRLS fit and the RANSAC fit (planes.fitter=ransac) each label a
region's pixels on-plane where the TRUE depth lies within max(5 cm, 4 %) of the plane along the ray;
a pixel is mislabelled when that disagrees with it belonging to the region's majority truth instance.
"""
import argparse, json, os, subprocess, sys, tempfile


def run(roomsense, rooms, sets, out):
    pairs = []
    for room in rooms:
        name = os.path.basename(room)
        pred = os.path.join(out, name + ".jsonl")
        labels = os.path.join(out, name + "_labels")
        cmd = [roomsense, "replay", room, "--json", pred, "--labels", labels]
        for s in sets:
            cmd += ["--set", s]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit("room_eval: %s failed (%d): %s" % (" ".join(cmd), r.returncode, r.stderr.strip().splitlines()[-1:]))
        pairs.append((room, pred, labels))
    return pairs


def score(scorer, pairs, out, tag):
    tsv = os.path.join(out, tag + "_pairs.tsv")
    with open(tsv, "w") as f:
        for room, pred, labels in pairs:
            f.write("%s\t%s\t%s\n" % (room, pred, labels))
    r = subprocess.run([sys.executable, scorer, "--pairs", tsv], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("room_eval: the scorer failed: " + r.stderr.strip())
    lines = [json.loads(l) for l in r.stdout.splitlines() if l.strip()]
    return lines[:-1], lines[-1]


def fmt(v, spec="%.2f"):
    return "-" if v is None else spec % v


def report(tag, frames, agg, pairs):
    print("== %s" % tag)
    print("%-6s %-10s %-11s %-9s %-9s %-8s %-8s %s" % ("room", "walls", "angle_deg", "floor", "ceiling",
                                                      "height", "mislabel", "camera (height m, pitch, roll deg)"))
    for f, (room, pred, _) in zip(frames, pairs):
        w = f["walls"]
        with open(pred) as fh:
            p = json.loads(fh.readline())
        cam = (p.get("room") or {}).get("camera") or {}
        deg = lambda r: None if r is None else r * 57.29577951308232
        camera = "%s %s %s" % (fmt(cam.get("height_m")), fmt(deg(cam.get("pitch_rad")), "%.1f"),
                               fmt(deg(cam.get("roll_rad")), "%.1f"))
        fl, ce = f["floor"], f["ceiling"]
        print("%-6s %-10s %-11s %-9s %-9s %-8s %-8s %s" % (
            f["frame_dir"], "%d/%d/%d" % (w["tp"], w["fp"], w["fn"]), "",
            "%d/%d/%d" % (fl["tp"], fl["fp"], fl["fn"]), "%d/%d/%d" % (ce["tp"], ce["fp"], ce["fn"]),
            fmt(f.get("height_rel_err"), "%.3f"), fmt(f.get("mislabel"), "%.3f"), camera))
    w = agg["walls"]
    print("walls: tp %d fp %d fn %d  precision %s recall %s  median angle %s deg, offset %s m" % (
        w["tp"], w["fp"], w["fn"], fmt(w["precision"]), fmt(w["recall"]), fmt(agg["wall_angle_deg_median"]),
        fmt(agg["wall_offset_m_median"], "%.3f")))
    for k in ("floor", "ceiling"):
        a = agg[k]
        print("%s: tp %d fp %d fn %d  recall %s precision %s" % (k, a["tp"], a["fp"], a["fn"], fmt(a["recall"]),
                                                                fmt(a["precision"])))
    print("height rel err median %s; mislabel median %s max %s" % (
        fmt(agg["height_rel_err_median"], "%.3f"), fmt(agg["mislabel_median"], "%.3f"), fmt(agg["mislabel_max"], "%.3f")))
    print("AGGREGATE " + json.dumps(agg))


def plane_fit_mislabels(roomsense, rooms, sets, out):
    import cv2
    import numpy as np
    totals = {}
    rows = []
    for fitter in ("irls", "ransac"):
        total = 0
        for room in rooms:
            name = os.path.basename(room)
            dump = os.path.join(out, fitter, name)
            pred = os.path.join(out, fitter, name + ".jsonl")
            os.makedirs(dump, exist_ok=True)
            cmd = [roomsense, "replay", room, "--json", pred, "--dump", dump, "--set", "planes.fitter=" + fitter]
            for s in sets:
                cmd += ["--set", s]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit("room_eval: %s failed: %s" % (" ".join(cmd), r.stderr.strip().splitlines()[-1:]))
            with open(pred) as fh:
                planes = json.loads(fh.readline())["planes"]["largest"]
            scene = json.load(open(os.path.join(room, "scene.json")))
            ids = cv2.imread(os.path.join(dump, "000000", "planes.png"), cv2.IMREAD_UNCHANGED)
            depth = cv2.imread(os.path.join(room, "depth.png"), cv2.IMREAD_UNCHANGED).astype(np.float64) / 1000
            inst = cv2.imread(os.path.join(room, "instances.png"), cv2.IMREAD_UNCHANGED)
            h, w = depth.shape
            u, v = np.meshgrid(np.arange(w), np.arange(h))
            rays = np.stack([(u - scene["cx"]) / scene["fx"], (v - scene["cy"]) / scene["fy"], np.ones_like(u, float)], -1)
            wrong = 0
            for k, p in enumerate(planes):
                region = (ids == k + 1) & (depth > 0)
                if not region.any():
                    continue
                values, counts = np.unique(inst[region], return_counts=True)
                majority = values[np.argmax(counts)]
                facing = rays[region] @ np.asarray(p["n"], float)
                with np.errstate(divide="ignore", invalid="ignore"):
                    z_plane = np.where(facing < 0, -p["d"] / facing, np.inf)
                z = depth[region]
                on = np.abs(z - z_plane) <= np.maximum(0.05, 0.04 * z)
                wrong += int(np.count_nonzero(on != (inst[region] == majority)))
            rows.append((fitter, name, wrong))
            total += wrong
        totals[fitter] = total
    print("%-6s %12s %12s" % ("room", "irls", "ransac"))
    for name in [os.path.basename(r) for r in rooms]:
        get = lambda f: [x[2] for x in rows if x[0] == f and x[1] == name][0]
        print("%-6s %12d %12d" % (name, get("irls"), get("ransac")))
    print("%-6s %12d %12d   ours / ransac %.3f" % ("all", totals["irls"], totals["ransac"],
                                                  totals["irls"] / max(1, totals["ransac"])))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roomsense")
    ap.add_argument("dev_dir")
    ap.add_argument("scorer")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--compare")
    ap.add_argument("--out")
    ap.add_argument("--plane-fits", action="store_true")
    a = ap.parse_args()
    rooms = sorted(os.path.join(a.dev_dir, d) for d in os.listdir(a.dev_dir)
                   if os.path.isfile(os.path.join(a.dev_dir, d, "scene.json")))
    if not rooms:
        sys.exit("room_eval: no frame directories with scene.json in " + a.dev_dir)
    out = a.out or tempfile.mkdtemp(prefix="room_eval_")
    os.makedirs(out, exist_ok=True)
    if a.plane_fits:
        plane_fit_mislabels(a.roomsense, rooms, a.set, out)
        return
    runs = [("ours", a.set)]
    if a.compare:
        runs.append((a.compare, a.set + [a.compare]))
    mislabelled = {}
    for tag, sets in runs:
        sub = os.path.join(out, tag.replace("=", "_"))
        os.makedirs(sub, exist_ok=True)
        pairs = run(a.roomsense, rooms, sets, sub)
        frames, agg = score(a.scorer, pairs, sub, "score")
        report(tag, frames, agg, pairs)
        mislabelled[tag] = sum(f.get("mislabel", 0) for f in frames)
    if a.compare:
        theirs = mislabelled[a.compare]
        print("mislabelled pixels, ours / %s: %s" % (a.compare, fmt(mislabelled["ours"] / theirs if theirs else None, "%.3f")))


if __name__ == "__main__":
    main()
