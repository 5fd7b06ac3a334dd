#!/usr/bin/python3
"""roomsense_downscale_capture: a frame-directory capture with ground truth, as a camera of half (or
1/FACTOR) the resolution would have seen it.

usage: downscale_capture.py IN_DIR OUT_DIR [--factor F]

For every frame directory under IN_DIR (IN_DIR itself, or IN_DIR/d*, IN_DIR/NNNNNN): left.png and
right.png averaged over FxF pixels (a sensor with pixels F times larger; cv2.INTER_AREA), labels.png
and instances.png taken at each block's centre pixel (nearest), depth PNGs likewise, calib.yaml and
scene.json with the intrinsics scaled (pixel centres kept: x' = (x + 0.5) / F - 0.5) and pixel boxes
scaled. The 3D ground truth (planes, doors, room) does not depend on the resolution. Used to compare a
capture processed at a lower size (rectify.output_width/height) with one taken at that size.
"""
import argparse, json, os, shutil, sys

import cv2
import numpy as np


def frame_dirs(root):
    if os.path.isfile(os.path.join(root, "left.png")):
        return [root]
    return sorted(os.path.join(root, d) for d in os.listdir(root)
                  if os.path.isfile(os.path.join(root, d, "left.png")))


def scale_px(v, f):
    return (v + 0.5) / f - 0.5


def scale_calib(src, dst, f):
    fs = cv2.FileStorage(src, cv2.FILE_STORAGE_READ)
    out = cv2.FileStorage(dst, cv2.FILE_STORAGE_WRITE)
    for key in ("image_width", "image_height"):
        out.write(key, int(fs.getNode(key).real()) // f)
    for key in ("M1", "D1", "M2", "D2", "R", "T", "R1", "R2", "P1", "P2", "Q"):
        node = fs.getNode(key)
        if node.empty():
            continue
        m = node.mat().astype(np.float64)
        if key in ("M1", "M2", "P1", "P2"):
            m[0, :] /= f
            m[1, :] /= f
            m[0, 2] = scale_px(m[0, 2] * f, f)
            m[1, 2] = scale_px(m[1, 2] * f, f)
        if key == "Q":
            m[0, 3] = -scale_px(-m[0, 3], f)
            m[1, 3] = -scale_px(-m[1, 3], f)
            m[2, 3] /= f
            m[3, 3] /= f  # (cx1 - cx2) / Tx: the difference of the principal points scales with 1/F
        out.write(key, m)
    out.release()


def scale_scene(src, dst, f):
    s = json.load(open(src))
    s["width"] //= f
    s["height"] //= f
    s["fx"] /= f
    s["fy"] /= f
    s["cx"] = scale_px(s["cx"], f)
    s["cy"] = scale_px(s["cy"], f)
    for key in ("doors", "open_boundaries", "windows"):
        for o in s.get(key, []):
            if o.get("bbox"):
                o["bbox"] = [scale_px(v, f) for v in o["bbox"]]
            if o.get("corners_px"):
                o["corners_px"] = [None if c is None else [scale_px(c[0], f), scale_px(c[1], f)]
                                   for c in o["corners_px"]]
    s["downscaled_by"] = f
    json.dump(s, open(dst, "w"))


def downscale(src_dir, dst_dir, f):
    os.makedirs(dst_dir, exist_ok=True)
    for name in os.listdir(src_dir):
        src = os.path.join(src_dir, name)
        dst = os.path.join(dst_dir, name)
        if name in ("left.png", "right.png"):
            img = cv2.imread(src, cv2.IMREAD_UNCHANGED)
            cv2.imwrite(dst, cv2.resize(img, (img.shape[1] // f, img.shape[0] // f), interpolation=cv2.INTER_AREA))
        elif name.endswith(".png"):
            img = cv2.imread(src, cv2.IMREAD_UNCHANGED)
            cv2.imwrite(dst, img[f // 2::f, f // 2::f][: img.shape[0] // f, : img.shape[1] // f])
        elif name == "calib.yaml":
            scale_calib(src, dst, f)
        elif name == "scene.json":
            scale_scene(src, dst, f)
        elif os.path.isfile(src):
            shutil.copy(src, dst)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--factor", type=int, default=2)
    a = p.parse_args()
    dirs = frame_dirs(a.input)
    if not dirs:
        sys.exit("downscale_capture: no frame directories (left.png) under " + a.input)
    for d in dirs:
        out = a.output if d == a.input else os.path.join(a.output, os.path.relpath(d, a.input))
        downscale(d, out, a.factor)
    print("downscale_capture: %d frame directories, 1/%d" % (len(dirs), a.factor))


if __name__ == "__main__":
    main()
