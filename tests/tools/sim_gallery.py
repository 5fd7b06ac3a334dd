#!/usr/bin/env python3
"""Renders simulated rooms with `roomsense simulate` and lays each left image beside its label image.

usage: sim_gallery.py ROOMSENSE OUT.png [--seeds 1 2 3 ...] [--size WxH]
Label colours: wall grey, floor brown, ceiling white, seen-through green, closed door red,
clutter blue, window yellow, void black.
"""
import argparse
import json
import os
import subprocess
import tempfile

import cv2
import numpy as np

COLOURS = np.array([[0, 0, 0], [150, 150, 150], [40, 80, 140], [250, 250, 250], [60, 200, 60],
                    [40, 40, 220], [200, 120, 40], [40, 220, 230]], np.uint8)  # BGR per class


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roomsense")
    ap.add_argument("out")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6])
    ap.add_argument("--size", default="640x480")
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.split("x"))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in a.seeds:
            d = os.path.join(tmp, str(seed))
            r = subprocess.run([a.roomsense, "simulate", "--seed", str(seed), "--out", d,
                                "--set", "sim.width=%d" % w, "--set", "sim.height=%d" % h],
                               capture_output=True, text=True, check=True)
            print(r.stdout.strip())
            left = cv2.imread(os.path.join(d, "left.png"))
            labels = COLOURS[cv2.imread(os.path.join(d, "labels.png"), cv2.IMREAD_UNCHANGED)]
            scene = json.load(open(os.path.join(d, "scene.json")))
            doors = ", ".join("%s %s" % (x["id"], x["state"]) for x in scene["doors"] + scene["open_boundaries"] if x["in_view"])
            caption = "seed %d: %s, %s%s" % (seed, scene["room"]["type"], scene["lighting"]["level"],
                                             ", " + doors if doors else "")
            row = np.hstack([left, labels])
            cv2.putText(row, caption, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(row, caption, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1, cv2.LINE_AA)
            rows.append(row)
    cv2.imwrite(a.out, np.vstack(rows))
    print("wrote", a.out)


if __name__ == "__main__":
    main()
