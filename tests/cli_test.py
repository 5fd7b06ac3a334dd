#!/usr/bin/env python3
"""The roomsense command line end to end, as integrators, test engineers and CI call it."""
import argparse
import json
import math
import os
import re
import shlex
import signal
import struct
import subprocess
import sys
import tempfile
import time
import unittest

ARGS = None

# Keys every per-frame JSON line carries (docs/interface.md), whatever stages exist.
FRAME_KEYS = {"frame", "t_ns", "valid", "timing_ms", "budget_ms", "deadline_miss"}
ROOM_TYPES = {"hall", "corridor", "kitchen", "dining", "bedroom", "bathroom", "unknown"}  # CONTRACT.md


def emulated(binary, *argv):
    """The command line running a built binary: through the emulator (qemu-user) in a cross build."""
    return [*shlex.split(ARGS.emulator), binary, *argv]


def scaled(seconds):
    """A timeout, longer under emulation."""
    return seconds * ARGS.timeout_scale


def one_thread():
    """What a run on one thread reports: under qemu-user /proc/self/status also counts the emulator's thread."""
    return "roomsense: threads: %d" % (2 if ARGS.emulator else 1)


def roomsense(*argv, timeout=120):
    return subprocess.run(emulated(ARGS.roomsense, *argv), capture_output=True, text=True, timeout=scaled(timeout))


def make_capture(path, *extra):
    subprocess.run(emulated(ARGS.make_capture, path, *extra), check=True, capture_output=True, timeout=scaled(120))
    return path


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


def png_bit_depth(path):
    with open(path, "rb") as f:
        return f.read(25)[24]


def png_pixels(path):
    """The set of values of an 8-bit one-channel PNG (the label images), decoded with zlib alone."""
    import zlib
    with open(path, "rb") as f:
        data = f.read()
    width, height = struct.unpack(">II", data[16:24])
    assert data[24] == 8 and data[25] == 0, path  # 8-bit grey
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        if kind == b"IDAT":
            idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    raw, prev, values = zlib.decompress(idat), bytearray(width), set()
    for y in range(height):
        f, line = raw[y * (width + 1)], bytearray(raw[y * (width + 1) + 1:(y + 1) * (width + 1)])
        for x in range(width):
            a, b = line[x - 1] if x else 0, prev[x]
            c = prev[x - 1] if x else 0
            if f == 1: line[x] = (line[x] + a) & 255
            elif f == 2: line[x] = (line[x] + b) & 255
            elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p_ = a + b - c
                pa, pb, pc = abs(p_ - a), abs(p_ - b), abs(p_ - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        values.update(line)
        prev = line
    return values


def euroc():
    return os.path.join(ARGS.data, "euroc_v1_01_easy")


def need_data(test):
    if not os.path.isdir(ARGS.data):
        test.skipTest("shared data not found")


def assert_floor_places_the_camera(case, capture, camera):
    """Replays CAPTURE's first frame; its room has a floor, and the camera's height above it and its pitch
    are within 5 cm and 2 degrees of CAMERA's (a scene.json's "camera"). Returns the JSON's room."""
    r = roomsense("replay", capture, "--json", "-")
    case.assertEqual(r.returncode, 0, r.stderr)
    room = json.loads(r.stdout.splitlines()[0])["room"]
    case.assertIsNotNone(room["floor"])
    case.assertAlmostEqual(room["camera"]["height_m"], camera["height_m"], delta=0.05)
    case.assertAlmostEqual(math.degrees(room["camera"]["pitch_rad"]), camera["pitch_deg"], delta=2.0)
    return room


def one_line_error(test, result):
    test.assertEqual(result.returncode, 2, result.stderr)
    lines = result.stderr.strip().splitlines()
    test.assertEqual(len(lines), 1, result.stderr)
    test.assertTrue(lines[0].startswith("roomsense: "), lines[0])
    return lines[0]


class Version(unittest.TestCase):
    def test_version_names_app_git_opencv_libcamera(self):
        r = roomsense("--version")
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        self.assertRegex(lines[0], r"^roomsense \d+\.\d+\.\d+ \(git ([0-9a-f]{12}(-dirty)?|unknown)\)")
        self.assertRegex(lines[1], r"^OpenCV 4\.6")
        self.assertRegex(lines[2], r"^libcamera 0\.0\.3")


class Config(unittest.TestCase):
    def test_print_config_is_default_yaml(self):
        r = roomsense("--print-config")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(ARGS.source, "config", "default.yaml")) as f:
            self.assertEqual(r.stdout, f.read())

    def test_set_shows_in_print_config(self):
        r = roomsense("replay", "x", "--set", "stereo.num_disparities=128", "--print-config")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("  num_disparities: 128\n", r.stdout)

    def test_bad_set_is_one_line(self):
        line = one_line_error(self, roomsense("replay", "x", "--set", "stereo.num_disparities=100"))
        self.assertIn("stereo.num_disparities", line)
        self.assertIn("multiple of 16", line)

    def test_unknown_key_in_file_is_one_line(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "c.yaml")
            with open(path, "w") as f:
                f.write("budget_ms: 50\nsteroe:\n  num_disparities: 64\n")
            line = one_line_error(self, roomsense("replay", "x", "--config", path))
            self.assertIn(path + ":3", line)
            self.assertIn("unknown key 'steroe.num_disparities'", line)


class Replay(unittest.TestCase):
    def test_euroc_json_lines_no_allocation_one_thread(self):
        need_data(self)
        r = roomsense("replay", euroc(), "--json", "-")
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        self.assertEqual(len(lines), 40)
        frames = [json.loads(l) for l in lines]
        for i, f in enumerate(frames):
            self.assertTrue(FRAME_KEYS <= f.keys(), f)
            self.assertEqual(f["frame"], i)
            self.assertTrue(f["valid"], f)
            self.assertIn("rectify", f["timing_ms"])
            self.assertIn("stereo", f["timing_ms"])
            self.assertIn("filter", f["timing_ms"])
            self.assertGreater(f["depth"]["matched_fraction"], 0.05)
            self.assertLessEqual(f["depth"]["filtered_fraction"], f["depth"]["matched_fraction"] + 1e-9)
            self.assertIn("diffuse", f["timing_ms"])
            self.assertGreater(f["depth"]["dense_fraction"], f["depth"]["filtered_fraction"])
            self.assertIsInstance(f["depth"]["diffusion_converged"], bool)
            self.assertIn("texture", f["timing_ms"])
            self.assertFalse(f["walls"]["colour"])  # EuRoC is grey: every gradient is kept
            self.assertGreaterEqual(f["walls"]["regions"], 1)
            self.assertTrue(0 <= f["walls"]["wall_fraction"] <= 1)
            self.assertGreaterEqual(f["timing_ms"]["total"], f["timing_ms"]["rectify"])
            # CONTRACT's room object: a real room, whose floor the camera sees in every frame
            room = f["room"]
            self.assertEqual(room["type"], "unknown")
            self.assertEqual((room["doors"], room["openings"]), ([], []))
            self.assertEqual(set(room["dims_m"]), {"width", "depth", "height"})
            self.assertIsNotNone(room["floor"], f)
            self.assertAlmostEqual(sum(c * c for c in room["floor"]["n"]), 1.0, places=3)
            self.assertGreater(room["floor"]["d"], 0)
            for w in room["walls"]:
                self.assertEqual(set(w) >= {"id", "n", "d"}, True)
                self.assertLess(abs(sum(a * b for a, b in zip(w["n"], room["floor"]["n"]))), 0.2)  # vertical
            self.assertIn("planes", f["timing_ms"])
            self.assertIn("room", f["timing_ms"])
            if i >= 3 and f["heap_allocs"] is not None:  # telemetry.warmup_frames = 3
                self.assertEqual(f["heap_allocs"], 0, f)
        self.assertEqual(frames[0]["t_ns"], 1403715273262142976)
        self.assertIn(one_thread(), r.stderr)
        self.assertRegex(r.stderr, r"roomsense: 40 frames, 0 invalid")

    def test_truncated_png_is_an_invalid_frame(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "3", "--size", "160x120")
            left = os.path.join(cap, "000001", "left.png")
            os.truncate(left, os.path.getsize(left) // 2)
            r = roomsense("replay", cap, "--json", "-")
            self.assertEqual(r.returncode, 0, r.stderr)
            frames = [json.loads(l) for l in r.stdout.splitlines()]
            self.assertEqual([f["valid"] for f in frames], [True, False, True])
            self.assertIn("truncated", frames[1]["reason"])
            self.assertIn("000001/left.png", frames[1]["reason"])
            self.assertRegex(r.stderr, r"3 frames, 1 invalid")

    def test_inconsistent_calibration_is_one_line(self):
        need_data(self)
        thaytan = os.path.join(ARGS.data, "calib", "opencv_stereo_yml_thaytan")
        line = one_line_error(self, roomsense("calib", os.path.join(thaytan, "intrinsics.yml"),
                                              os.path.join(thaytan, "extrinsics.yml")))
        self.assertIn("Q does not match P1/P2", line)
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "1", "--size", "160x120")
            line = one_line_error(self, roomsense(
                "replay", cap, "--set", "calibration.path=" + os.path.join(thaytan, "intrinsics.yml"),
                "--set", "calibration.extrinsics_path=" + os.path.join(thaytan, "extrinsics.yml"),
                "--set", "calibration.translation_scale_to_m=0.001"))
            self.assertIn("Q does not match P1/P2", line)

    def test_startup_report_survives_a_long_capture_path(self):
        need_data(self)
        # The start-up report names the capture and both calibration files; a deep path must not cut it short.
        with tempfile.TemporaryDirectory() as d:
            deep = os.path.join(d, *(["a-rather-long-directory-name-%d" % i for i in range(8)]))
            os.makedirs(deep)
            link = os.path.join(deep, "euroc")
            os.symlink(os.path.abspath(euroc()), link)
            r = roomsense("replay", link, "--frames", "1")
            self.assertEqual(r.returncode, 0, r.stderr)
            report = [l for l in r.stderr.splitlines() if l.startswith("roomsense: memory: arena")]
            self.assertEqual(len(report), 1, r.stderr)
            self.assertTrue(report[0].endswith("MiB used"), report[0])
            self.assertIn(os.path.join(link, "cam1", "sensor.yaml"), r.stderr)

    def test_calib_check_prints_the_rig(self):
        need_data(self)
        r = roomsense("calib", os.path.join(euroc(), "cam0", "sensor.yaml"), os.path.join(euroc(), "cam1", "sensor.yaml"),
                      "--size", "752x480")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("baseline 0.1101 m", r.stdout)
        line = one_line_error(self, roomsense("calib", os.path.join(euroc(), "cam0", "sensor.yaml"),
                                              os.path.join(euroc(), "cam1", "sensor.yaml"), "--size", "640x480"))
        self.assertIn("does not match the frames", line)

    def test_missing_capture_is_one_line(self):
        line = one_line_error(self, roomsense("replay", "/nonexistent/capture"))
        self.assertIn("/nonexistent/capture", line)

    def test_dump_writes_rectified_pair(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "2", "--size", "200x150", "--distorted")
            out = os.path.join(d, "dump")
            r = roomsense("replay", cap, "--dump", out, "--labels", os.path.join(d, "labels"))
            self.assertEqual(r.returncode, 0, r.stderr)
            for i in range(2):  # every frame's pixel classes, at the left image's size
                self.assertEqual(png_size(os.path.join(d, "labels", "%06d.png" % i)), (200, 150))
                self.assertEqual(png_size(os.path.join(out, "%06d" % i, "labels.png")), (200, 150))
            for i in range(2):
                for name in ("rectified_left.png", "rectified_right.png", "disparity.png", "disparity_filtered.png",
                             "depth_dense.png", "depth_confidence.png", "regions.png", "wall_mask.png"):
                    self.assertEqual(png_size(os.path.join(out, "%06d" % i, name)), (200, 150))
                for name in ("disparity.png", "disparity_filtered.png", "depth_dense.png", "regions.png"):
                    self.assertEqual(png_bit_depth(os.path.join(out, "%06d" % i, name)), 16, name)
                self.assertEqual(png_bit_depth(os.path.join(out, "%06d" % i, "wall_mask.png")), 8)
                self.assertEqual(png_bit_depth(os.path.join(out, "%06d" % i, "labels.png")), 8)
            self.assertEqual(sorted(os.listdir(os.path.join(d, "labels"))), ["000000.png", "000001.png"])

    def test_dump_writes_room_views(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "2", "--size", "200x150")
            out = os.path.join(d, "dump")
            r = roomsense("replay", cap, "--dump", out)
            self.assertEqual(r.returncode, 0, r.stderr)
            for i in range(2):  # the room drawn on the left image, and seen from above
                frame = os.path.join(out, "%06d" % i)
                self.assertEqual(png_size(os.path.join(frame, "overlay.png")),
                                 png_size(os.path.join(frame, "rectified_left.png")))
                self.assertEqual(png_size(os.path.join(frame, "overlay.png")), (200, 150))
                self.assertEqual(png_size(os.path.join(frame, "topview.png")), (480, 480))

    def test_a_far_strip_of_floor_between_furniture_is_placed_by_the_ceilings_up(self):
        need_data(self)
        # d001: a hall seen past a sofa and a cabinet, its floor 7 % of the view in a strip 2-3.5 m off,
        # its ceiling's creases in view. The walls' up leaves the floor's few points spread; the ceiling's
        # gathers them, and the furniture standing on the floor does not make it a wall's foot.
        room = os.path.join(ARGS.data, "dev", "d001")
        with open(os.path.join(room, "scene.json")) as f:
            camera = json.load(f)["camera"]
        found = assert_floor_places_the_camera(self, room, camera)
        self.assertIsNotNone(found["ceiling"])
        r = roomsense("replay", room, "--json", "-", "--set", "room.floor_from_ceiling=false")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIsNone(json.loads(r.stdout.splitlines()[0])["room"]["floor"])

    def test_doors_of_a_rendered_room_are_in_the_json_the_labels_and_the_dumps(self):
        need_data(self)
        # d006: an open doorway 0.77 m wide straight ahead; d000: a closed door 0.70 m wide.
        with tempfile.TemporaryDirectory() as d:
            for name, state, width in (("d006", "open", 0.77), ("d000", "closed", 0.70)):
                room = os.path.join(ARGS.data, "dev", name)
                with open(os.path.join(room, "scene.json")) as f:
                    truth = json.load(f)["doors"][0]
                dump = os.path.join(d, name)
                r = roomsense("replay", room, "--json", "-", "--dump", dump)
                self.assertEqual(r.returncode, 0, r.stderr)
                frame = json.loads(r.stdout.splitlines()[0])
                self.assertIn("doors", frame["timing_ms"])
                doors = frame["room"]["doors"]
                self.assertEqual([x["state"] for x in doors], [state], doors)
                self.assertLess(abs(doors[0]["width_m"] - width), 0.12, doors)
                centre_error = sum((a - b) ** 2 for a, b in zip(doors[0]["center"], truth["center"])) ** 0.5
                self.assertLess(centre_error, 0.3, doors)
                self.assertEqual(frame["room"]["openings"], [])
                self.assertIn("roomsense: doors: %d open, %d closed, 0 open boundaries found, in 1 of 1 frames"
                              % (state == "open", state == "closed"), r.stderr)
                labels = png_pixels(os.path.join(dump, "000000", "labels.png"))
                self.assertIn(4 if state == "open" else 5, labels)
                self.assertTrue(os.path.isfile(os.path.join(dump, "000000", "door_grids.png")))
                # On the link too: the descriptor's door, in mm.
                link = os.path.join(d, name + ".link")
                self.assertEqual(roomsense("replay", room, "--link", link).returncode, 0)
                decoded = roomsense("decode", link)
                self.assertEqual(decoded.returncode, 0, decoded.stderr)
                wire = json.loads(decoded.stdout.splitlines()[0])["message"]["doors"]
                self.assertEqual([x["state"] for x in wire], [state])
                self.assertLess(abs(wire[0]["width_mm"] - 1000 * doors[0]["width_m"]), 1.5)

    def test_the_rooms_function_is_in_the_json_and_on_the_link(self):
        need_data(self)
        # d005: a dining room with an open boundary onto a hall (seed 000's kitchen-or-dining rule);
        # d006: a bedroom, its one open door in view (the single-door rule, by size).
        with tempfile.TemporaryDirectory() as d:
            for name, kind, rule in (("d005", "dining", "boundary"), ("d006", "bedroom", "single_door")):
                room = os.path.join(ARGS.data, "dev", name)
                link = os.path.join(d, name + ".link")
                r = roomsense("replay", room, "--json", "-", "--link", link)
                self.assertEqual(r.returncode, 0, r.stderr)
                frame = json.loads(r.stdout.splitlines()[0])
                self.assertIn("function", frame["timing_ms"])
                self.assertEqual(frame["room"]["type"], kind, frame["function"])
                self.assertEqual(frame["function"]["rule"], rule)
                self.assertGreater(frame["room"]["type_conf"], 0)
                self.assertIn("roomsense: function: %s in 1" % kind, r.stderr)
                wire = json.loads(roomsense("decode", link).stdout.splitlines()[0])["message"]
                self.assertEqual(wire["function"], kind)
                self.assertEqual(wire["function_confidence_pct"], round(100 * frame["room"]["type_conf"]))
                self.assertEqual(sorted(x["beyond"] for x in wire["doors"]),
                                 sorted(x.get("beyond", {"type": "unknown"})["type"]
                                        for x in frame["room"]["doors"] + frame["room"]["openings"]))
                if name == "d005":  # beyond the boundary: the hall it adjoins
                    self.assertEqual([o["beyond"]["type"] for o in frame["room"]["openings"]], ["hall"])
                # The rule switched off: the room is not said to be what it said.
                off = roomsense("replay", room, "--json", "-", "--set", "function.rule_%s=false" % rule)
                self.assertNotEqual(json.loads(off.stdout.splitlines()[0])["room"]["type"], kind)

    def test_frames_limits_the_run(self):
        need_data(self)
        r = roomsense("replay", euroc(), "--json", "-", "--frames", "5")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(r.stdout.splitlines()), 5)


class Simulate(unittest.TestCase):
    def test_simulate_writes_a_frame_directory(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "room")
            r = roomsense("simulate", "--seed", "7", "--kind", "corridor", "--out", out, "--set", "sim.width=160",
                          "--set", "sim.height=120")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertRegex(r.stdout, r"1 frame of a corridor .* s per rendered pair")
            for name in ("left.png", "right.png", "depth.png", "labels.png", "calib.yaml", "scene.json"):
                self.assertTrue(os.path.exists(os.path.join(out, name)), name)
            self.assertEqual(png_size(os.path.join(out, "left.png")), (160, 120))
            with open(os.path.join(out, "scene.json")) as f:
                scene = json.load(f)
            self.assertEqual(scene["room"]["type"], "corridor")
            # The capture replays through the same loop.
            r = roomsense("replay", out, "--json", "-")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertTrue(json.loads(r.stdout.splitlines()[0])["valid"])

    def test_a_drive_is_fused_into_one_room_with_its_odometry(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "drive")
            r = roomsense("simulate", "--seed", "34", "--kind", "hall", "--frames", "12", "--out", out,
                          "--set", "sim.width=320", "--set", "sim.height=240")
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(out, "odometry", "data.csv")) as f:
                rows = [l for l in f if not l.startswith("#")]
            self.assertEqual(len(rows), 12)
            dump = os.path.join(d, "dump")
            r = roomsense("replay", out, "--json", "-", "--dump", dump)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("odometry from", r.stderr)
            frames = [json.loads(l) for l in r.stdout.splitlines()]
            fused = [f["room"]["frames_fused"] for f in frames]
            self.assertEqual(fused[0], 1)
            self.assertGreaterEqual(fused[-1], 8, fused)  # most frames register
            self.assertEqual(fused, sorted(fused))         # one room: it only grows
            for f in frames:
                self.assertIn("fuse", f["timing_ms"])
                self.assertTrue(f["fuse"]["odometry"])
                if not f["fuse"]["registered"]:
                    self.assertTrue(f["fuse"]["reason"])
            # Each frame's room is the fused one: a wall seen early is still there at the end.
            self.assertGreaterEqual(len(frames[-1]["room"]["walls"]), len(frames[0]["room"]["walls"]))
            self.assertTrue(os.path.isfile(os.path.join(dump, "000011", "topview.png")))
            # The same input, the same descriptors, run after run (but for the clock's fields).
            streams = []
            for k in range(2):
                link = os.path.join(d, "run%d.link" % k)
                self.assertEqual(roomsense("replay", out, "--link", link, "--set", "budget_ms=10000").returncode, 0)
                dec = roomsense("decode", link)
                msgs = [json.loads(l)["message"] for l in dec.stdout.splitlines()
                        if json.loads(l).get("type") == "roomsense.v1.RoomDescriptor"]
                for m in msgs:
                    m.pop("emit_t_ns"), m.pop("total_us")
                streams.append(msgs)
            self.assertEqual(len(streams[0]), 12)
            self.assertEqual(streams[0], streams[1])
            # Each frame on its own, as before the fuse stage: no frames_fused.
            r = roomsense("replay", out, "--json", "-", "--set", "fuse.enabled=false", "--frames", "2")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertNotIn("frames_fused", json.loads(r.stdout.splitlines()[-1])["room"])
            # A broken odometry file is a start-up error naming its line.
            with open(os.path.join(out, "odometry", "data.csv"), "a") as f:
                f.write("1200000000,0.5,north,0.1\n")
            line = one_line_error(self, roomsense("replay", out))
            self.assertIn("data.csv:14", line)
            self.assertIn("y [m]", line)

    def test_no_stage_reads_scratch_it_did_not_write(self):
        # The stages share one scratch region (each stage's is dead once its run returns). Filled with a
        # byte before every stage and after the last, it must change nothing: not the JSON, the labels or
        # the dumps, over a drive whose room is fused from frame to frame (and a rendered room with a door).
        clock = ("timing_ms", "t_ns", "skew_ns", "work_ms", "deadline_miss", "heap_allocs")

        def outputs(capture, d, tag, *extra):
            dump, labels = os.path.join(d, tag + "_dump"), os.path.join(d, tag + "_labels")
            r = roomsense("replay", capture, "--json", "-", "--labels", labels, "--dump", dump,
                          "--set", "budget_ms=10000", *extra)
            self.assertEqual(r.returncode, 0, r.stderr)
            frames = [{k: v for k, v in json.loads(l).items() if k not in clock} for l in r.stdout.splitlines()]
            files = {}
            for top in (labels, dump):
                for root, _, names in os.walk(top):
                    for n in names:
                        with open(os.path.join(root, n), "rb") as f:
                            files[os.path.relpath(os.path.join(root, n), top)] = f.read()
            return frames, files

        with tempfile.TemporaryDirectory() as d:
            drive = os.path.join(d, "drive")
            r = roomsense("simulate", "--seed", "34", "--kind", "hall", "--frames", "3", "--out", drive,
                          "--set", "sim.width=320", "--set", "sim.height=240")
            self.assertEqual(r.returncode, 0, r.stderr)
            captures = [drive]
            if os.path.isdir(os.path.join(ARGS.data, "dev", "d006")):
                captures.append(os.path.join(ARGS.data, "dev", "d006"))
            for i, capture in enumerate(captures):
                plain = outputs(capture, d, "plain%d" % i)
                self.assertTrue(plain[0] and plain[1])
                for byte in (0, 255):
                    filled = outputs(capture, d, "fill%d_%d" % (i, byte), "--set", "memory.scratch_fill=%d" % byte)
                    self.assertEqual(filled[0], plain[0],
                                     "JSON of %s with the scratch filled with %d" % (capture, byte))
                    changed = [n for n in plain[1] if filled[1].get(n) != plain[1][n]]
                    self.assertEqual(changed, [], "files of %s with the scratch filled with %d" % (capture, byte))

    def test_a_low_camera_in_a_corridor_finds_its_floor_where_furniture_tilts_the_walls_up(self):
        # Seed 13's corridor: a camera 0.25 m up, the floor measured along its planks' edges, the walls'
        # planes tilted by what stands at them. Up from the walls leaves the floor's points spread; the
        # low points give the floor and the camera's height and pitch.
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "room")
            r = roomsense("simulate", "--seed", "13", "--kind", "corridor", "--out", out)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(out, "scene.json")) as f:
                camera = json.load(f)["camera"]
            assert_floor_places_the_camera(self, out, camera)

    def test_bad_kind_is_one_line(self):
        line = one_line_error(self, roomsense("simulate", "--kind", "garage", "--out", "/tmp/x"))
        self.assertIn("sim.kind", line)
        self.assertIn("garage", line)


class Bench(unittest.TestCase):
    def test_bench_json_rows_with_peers(self):
        r = roomsense("bench", "stereo", "--size", "160x120", "--json", "--repetitions", "3", timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = [json.loads(l) for l in r.stdout.splitlines() if l.startswith("{")]
        impls = {row["impl"] for row in rows}
        self.assertEqual(impls, {"ours", "opencv-stereosgbm-3way", "opencv-stereobm"})
        for row in rows:
            self.assertEqual(row["stage"], "stereo")
            self.assertEqual(row["size"], [160, 120])
            self.assertGreater(row["median_ms"], 0)
            self.assertGreaterEqual(row["p90_ms"], row["median_ms"])
            self.assertEqual(row["runs"], 3)

    def test_bench_diffusion_rows_carry_their_residuals(self):
        # Ours, Eigen's CG to the residual ours reached, and the fast global smoother measured in the same
        # system: every row has a number (issue: "each row carries the final residual").
        r = roomsense("bench", "diffusion", "--size", "160x120", "--json", "--repetitions", "3", timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = {row["impl"]: row for row in (json.loads(l) for l in r.stdout.splitlines() if l.startswith("{"))}
        self.assertEqual(set(rows), {"ours", "eigen-conjugate-gradient", "opencv-fast-global-smoother"})
        ours, cg, fgs = rows["ours"], rows["eigen-conjugate-gradient"], rows["opencv-fast-global-smoother"]
        self.assertTrue(ours["converged"])
        self.assertLessEqual(ours["residual"], 0.01)
        self.assertLessEqual(cg["residual"], ours["residual"])
        self.assertEqual(cg["unknowns"], ours["unknowns"])
        self.assertIsInstance(fgs["residual"], float)
        self.assertGreater(fgs["residual"], 0)

    def test_bench_room_stage_rows(self):
        r = roomsense("bench", "edges", "planes", "room", "doors", "--size", "160x120", "--json", "--repetitions",
                      "3", timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = [json.loads(l) for l in r.stdout.splitlines() if l.startswith("{")]
        self.assertEqual([(row["stage"], row["impl"]) for row in rows],
                         [("edges", "ours"), ("planes", "ours"), ("planes", "ransac"), ("room", "ours"),
                          ("room-total", "ours"), ("doors", "ours")])
        for row in rows:
            self.assertEqual(row["size"], [160, 120])
            self.assertGreater(row["median_ms"], 0)
            self.assertEqual(row["runs"], 3)
            self.assertIn(row["heap_allocs"], (0, None))  # the stages do not allocate

    def test_bench_unknown_stage_is_one_line(self):
        line = one_line_error(self, roomsense("bench", "warp"))
        self.assertIn("warp", line)


class Link(unittest.TestCase):
    PROTO_DIR = property(lambda self: os.path.join(ARGS.source, "app", "link"))

    def replay_to(self, link, *extra):
        return roomsense("replay", euroc(), "--link", link, "--json", "-", *extra)

    def test_replay_streamed_to_a_file_decodes_frame_for_frame(self):
        need_data(self)
        with tempfile.TemporaryDirectory() as d:
            stream = os.path.join(d, "link.bin")
            r = self.replay_to(stream)
            self.assertEqual(r.returncode, 0, r.stderr)
            frames = [json.loads(l) for l in r.stdout.splitlines()]
            self.assertRegex(r.stderr, r"link: \d+ messages sent, 0 dropped")
            payloads = os.path.join(d, "payloads")
            dec = roomsense("decode", stream, "--payloads", payloads)
            self.assertEqual(dec.returncode, 0, dec.stderr)
            lines = [json.loads(l) for l in dec.stdout.splitlines()]
            descriptors = [l for l in lines if l.get("type") == "roomsense.v1.RoomDescriptor"]
            statuses = [l for l in lines if l.get("type") == "roomsense.v1.Status"]
            self.assertFalse([l for l in lines if l.get("damaged")])
            self.assertEqual(len(descriptors), len(frames))
            for f, m in zip(frames, descriptors):
                self.assertEqual(m["message"]["frame"], f["frame"])
                self.assertEqual(m["message"]["capture_t_ns"], f["t_ns"])
                self.assertEqual(m["message"]["valid"], f["valid"])
            self.assertEqual(statuses[-1]["message"]["frames"], len(frames))
            # Every payload decodes with protoc against the shipped schema.
            names = sorted(os.listdir(payloads))
            self.assertEqual(len(names), len(lines))
            self.assertRegex(names[7], r"^000007\.roomsense\.v1\.(RoomDescriptor|Status)\.bin$")
            for name in names:
                kind = name.split(".", 1)[1][:-len(".bin")]
                with open(os.path.join(payloads, name), "rb") as f:
                    p = subprocess.run(["protoc", "--decode", kind, "-I", self.PROTO_DIR, "roomsense.proto"],
                                       stdin=f, capture_output=True)
                self.assertEqual(p.returncode, 0, name + ": " + p.stderr.decode())
            # The repository's Python decoder reads the same stream.
            py = subprocess.run([sys.executable, os.path.join(ARGS.source, "tests", "tools", "decode_link.py"), stream],
                                capture_output=True, text=True)
            self.assertEqual(py.returncode, 0, py.stderr)
            self.assertEqual(len(py.stdout.splitlines()), len(lines))

    def test_garbage_spliced_in_loses_only_the_frames_it_hits(self):
        need_data(self)
        with tempfile.TemporaryDirectory() as d:
            stream = os.path.join(d, "link.bin")
            r = self.replay_to(stream, "--frames", "20")
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(stream, "rb") as f:
                data = f.read()
            frames = data.split(b"\0")[:-1]
            # Garbage into frames 3 and 11 (inside them), and a burst between frames 6 and 7.
            hit = {3, 11}
            damaged = b""
            for i, fr in enumerate(frames):
                if i in hit:
                    fr = fr[:5] + bytes([0x5A, 0xA5, 0x33]) + fr[5:]
                damaged += fr + b"\0"
                if i == 6:
                    damaged += bytes(range(1, 200)) + b"\0" + bytes(range(7, 90))
            with open(stream, "wb") as f:
                f.write(damaged)
            dec = roomsense("decode", stream)
            self.assertEqual(dec.returncode, 0, dec.stderr)
            lines = [json.loads(l) for l in dec.stdout.splitlines()]
            good = [l["sequence"] for l in lines if not l.get("damaged")]
            # Frame 7 is eaten by the unterminated garbage in front of it; 3 and 11 by their own damage.
            expected = [i for i in range(len(frames)) if i not in hit and i != 7]
            self.assertEqual(good, expected)
            self.assertGreaterEqual(len([l for l in lines if l.get("damaged")]), 3)

    def test_a_pty_nobody_reads_drops_but_never_blocks(self):
        need_data(self)
        import pty
        try:
            master, slave = pty.openpty()
        except OSError as e:
            self.skipTest("no pseudo-terminals in this environment: %s" % e)
        try:
            name = os.ttyname(slave)
            r = self.replay_to(name)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(len(r.stdout.splitlines()), 40)
            m = re.search(r"link: (\d+) messages sent, (\d+) dropped", r.stderr)
            self.assertIsNotNone(m, r.stderr)
            self.assertIn("serial", r.stderr)
        finally:
            os.close(master)
            os.close(slave)

    def test_decode_of_a_missing_file_is_one_line(self):
        line = one_line_error(self, roomsense("decode", "/nonexistent/link.bin"))
        self.assertIn("/nonexistent/link.bin", line)

    def test_a_directory_as_link_is_one_line(self):
        need_data(self)
        with tempfile.TemporaryDirectory() as d:
            line = one_line_error(self, roomsense("replay", euroc(), "--link", d))
            self.assertIn("directory", line)


def write_calib(path, src, t_factor=1.0):
    """A calib.yaml with only M1 D1 M2 D2 R T of `src`, T multiplied by t_factor (a flipped sign, millimetres)."""
    import cv2
    fs = cv2.FileStorage(src, cv2.FILE_STORAGE_READ)
    out = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    out.write("image_width", int(fs.getNode("image_width").real()))
    out.write("image_height", int(fs.getNode("image_height").real()))
    for k in ("M1", "D1", "M2", "D2", "R"):
        out.write(k, fs.getNode(k).mat())
    out.write("T", fs.getNode("T").mat() * t_factor)
    out.release()


class NewUser(unittest.TestCase):
    """What a new user hit (each test failed on the build before the fix)."""

    def test_options_before_the_subcommand_apply(self):
        r = roomsense("--set", "stereo.num_disparities=128", "run", "--print-config")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("  num_disparities: 128\n", r.stdout)
        with tempfile.TemporaryDirectory() as d:
            cfg = os.path.join(d, "my.yaml")
            with open(cfg, "w") as f:
                f.write("source: replay\n")
            line = one_line_error(self, roomsense("--config", cfg, "run", "--frames", "2"))
            self.assertIn("replay.path", line)  # the file was read: it asks for the capture
            other = os.path.join(d, "other.yaml")
            with open(other, "w") as f:
                f.write("budget_ms: 50\n")
            line = one_line_error(self, roomsense("--config", cfg, "run", "--config", other))
            self.assertIn("--config given twice", line)

    def test_a_closed_stdout_ends_the_run(self):
        proc = subprocess.Popen(emulated(ARGS.roomsense, "run", "--json", "-", "--set", "sim.width=160", "--set",
                                         "sim.height=120"), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        proc.stdout.readline()
        proc.stdout.close()  # as 'head -1' does
        try:
            _, err = proc.communicate(timeout=scaled(60))
        except subprocess.TimeoutExpired:
            proc.kill()
            self.fail("the run went on after its output was closed")
        self.assertNotEqual(proc.returncode, 0)
        self.assertRegex(err.decode().strip().splitlines()[-1], r"^roomsense: --json stdout: write failed")

    def test_a_full_json_output_fails_after_the_summary(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "2", "--size", "160x120")
            r = roomsense("replay", cap, "--json", "/dev/full")
            self.assertEqual(r.returncode, 1, r.stderr)
            lines = r.stderr.strip().splitlines()
            self.assertIn("No space left on device", lines[-1])
            self.assertIn("/dev/full", lines[-1])
            self.assertTrue(any("frames, " in l for l in lines[:-1]), r.stderr)  # the summary came first

    def test_a_missing_serial_device_is_not_created(self):
        path = "/dev/ttyRoomsenseCli0"
        self.assertFalse(os.path.exists(path))
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "3", "--size", "160x120")
            r = roomsense("replay", cap, "--link", path)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertFalse(os.path.exists(path), "the link created " + path)
            self.assertIn("device absent", r.stderr)
            self.assertRegex(r.stderr, r"link: 0 messages sent, 4 dropped")

    def test_sent_and_written_agree_on_a_full_device(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "3", "--size", "160x120")
            r = roomsense("replay", cap, "--link", "/dev/full", "--set", "link.reopen_backoff_ms=1")
            self.assertEqual(r.returncode, 0, r.stderr)
            m = re.search(r"link: (\d+) messages sent, (\d+) dropped, (\d+) unsent at exit, (\d+) bytes written", r.stderr)
            self.assertIsNotNone(m, r.stderr)
            self.assertEqual((m.group(1), m.group(4)), ("0", "0"), r.stderr)

    def test_every_constraint_of_a_key_is_the_schemas(self):
        line = one_line_error(self, roomsense("--set", "stereo.block_size=8", "--print-config"))
        self.assertIn("--set stereo.block_size=8", line)
        self.assertIn("is not odd", line)

    def test_a_key_given_twice_is_refused_with_its_line(self):
        with tempfile.TemporaryDirectory() as d:
            cfg = os.path.join(d, "dup.yaml")
            with open(cfg, "w") as f:
                f.write("budget_ms: 80\nsim:\n  width: 320\n  height: 240\n  width: 640\n")
            line = one_line_error(self, roomsense("run", "--config", cfg, "--print-config"))
            self.assertIn(cfg + ":5: key 'sim.width' given twice (first at line 3)", line)

    def test_output_paths_are_checked_first_and_only_the_last_folder_is_made(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "1", "--size", "160x120")
            for option in ("--dump", "--labels", "--json"):
                target = os.path.join(d, "missing", "deeper", "x")
                line = one_line_error(self, roomsense("replay", cap, option, target))  # before any start-up report
                self.assertIn(option + " " + target, line)
                self.assertFalse(os.path.exists(os.path.join(d, "missing")))
            r = roomsense("replay", cap, "--dump", os.path.join(d, "new"))
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertTrue(os.path.isfile(os.path.join(d, "new", "000000", "disparity.png")))

    def test_swapped_views_are_told_once(self):
        need_data(self)
        with tempfile.TemporaryDirectory() as d:
            room = os.path.join(ARGS.data, "dev", "d000")
            import shutil
            shutil.copy(os.path.join(room, "left.png"), os.path.join(d, "right.png"))
            shutil.copy(os.path.join(room, "right.png"), os.path.join(d, "left.png"))
            shutil.copy(os.path.join(room, "calib.yaml"), os.path.join(d, "calib.yaml"))
            r = roomsense("replay", d, "--json", "-")
            self.assertEqual(r.returncode, 0, r.stderr)
            warnings = [l for l in r.stderr.splitlines() if "stereo views look exchanged" in l]
            self.assertEqual(len(warnings), 1, r.stderr)
            self.assertIn("sign of the calibration's T", warnings[0])
            self.assertTrue(json.loads(r.stdout.splitlines()[0])["depth"]["views_look_swapped"])
            ok = roomsense("replay", room, "--json", "-")
            self.assertNotIn("exchanged", ok.stderr)
            self.assertFalse(json.loads(ok.stdout.splitlines()[0])["depth"]["views_look_swapped"])

    def test_a_calibration_with_a_flipped_t_is_refused(self):
        need_data(self)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "flipped.yaml")
            write_calib(path, os.path.join(ARGS.data, "dev", "d000", "calib.yaml"), -1.0)
            line = one_line_error(self, roomsense("calib", path))
            self.assertIn("to the LEFT of the first", line)

    def test_calib_names_its_own_flag_for_millimetres(self):
        need_data(self)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "mm.yaml")
            write_calib(path, os.path.join(ARGS.data, "dev", "d000", "calib.yaml"), 1000.0)
            line = one_line_error(self, roomsense("calib", path))
            self.assertIn("--translation-scale 0.001", line)
            self.assertNotIn("calibration.translation_scale_to_m", line)

    def test_calib_of_a_file_that_is_no_calibration_says_so(self):
        line = one_line_error(self, roomsense("calib", os.path.join(ARGS.source, "README.md")))
        self.assertIn("not a calibration file", line)
        self.assertNotIn("camera_info file describes one camera", line)

    def test_usage_errors_exit_2(self):
        r = roomsense()
        self.assertEqual(r.returncode, 2)
        self.assertIn("Usage", r.stderr)
        r = roomsense("run", "--frames", "-1")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("not a frame count", r.stderr)
        self.assertEqual(roomsense("bogus").returncode, 2)
        self.assertEqual(roomsense("--help").returncode, 0)

    def test_the_budget_is_held_against_the_work_not_the_wait(self):
        # The simulated camera renders in acquire; a budget below the render time but above the work misses nothing.
        r = roomsense("run", "--frames", "4", "--json", "-", "--set", "sim.width=160", "--set", "sim.height=120")
        self.assertEqual(r.returncode, 0, r.stderr)
        for f in map(json.loads, r.stdout.splitlines()):
            t = f["timing_ms"]
            self.assertAlmostEqual(f["work_ms"], t["total"] - t["acquire"], delta=0.01)
            self.assertEqual(f["deadline_miss"], f["work_ms"] > f["budget_ms"], f)
        self.assertIn("(total less acquire, held against budget_ms)", r.stderr)

    def test_invalid_frames_are_told_on_stderr(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "3", "--size", "160x120")
            with open(os.path.join(cap, "000001", "left.png"), "r+b") as f:
                f.truncate(100)
            r = roomsense("replay", cap)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertRegex(r.stderr, r"roomsense: frame 1 invalid: .*000001/left.png")
            self.assertIn("the source ended", r.stderr)

    def test_decode_names_enums_and_fails_on_no_valid_frame(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "2", "--size", "160x120")
            stream = os.path.join(d, "link.bin")
            out = os.path.join(d, "frames.json")
            self.assertEqual(roomsense("replay", cap, "--link", stream, "--json", out).returncode, 0)
            with open(out) as f:
                frames = [json.loads(l) for l in f]
            dec = roomsense("decode", stream)
            self.assertEqual(dec.returncode, 0, dec.stderr)
            lines = [json.loads(l) for l in dec.stdout.splitlines()]
            desc = [l["message"] for l in lines if l["type"] == "roomsense.v1.RoomDescriptor"]
            # STATUS_NO_ROOM exactly when the descriptor carries no floor and no wall
            for m in desc:
                self.assertEqual("no_room" in m["status_flags"], not m.get("floor") and not m.get("walls"), m)
            # the room's function by its name, as the JSON says it (CONTRACT's vocabulary)
            for m, j in zip(desc, frames):
                self.assertEqual(m.get("function", "unknown"), j["room"]["type"] if "room" in j else "unknown", m)
                self.assertIn(m.get("function", "unknown"), ROOM_TYPES)
            status = [l["message"] for l in lines if l["type"] == "roomsense.v1.Status"][-1]
            self.assertIn("stereo", [s["stage"] for s in status["stages"]])
            bad = roomsense("decode", os.path.join(cap, "000000", "left.png"))
            self.assertEqual(bad.returncode, 1, bad.stderr)
            self.assertIn("no valid message", bad.stderr)

    def test_dumps_that_hold_numbers_have_a_view(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "1", "--size", "160x120")
            out = os.path.join(d, "dump")
            r = roomsense("replay", cap, "--dump", out)
            self.assertEqual(r.returncode, 0, r.stderr)
            for name in ("disparity_view.png", "disparity_filtered_view.png", "depth_dense_view.png", "regions_view.png"):
                path = os.path.join(out, "000000", name)
                self.assertTrue(os.path.isfile(path), name)
                w, h = png_size(path)
                self.assertEqual(w, 160)
                if name != "regions_view.png":
                    self.assertGreater(h, 120)  # the colour bar below the image

    def test_the_sysroot_list_has_every_library_the_build_needs(self):
        # toolchains/make-sysroot.sh puts the board's -dev packages into the sysroot: every one that
        # .ci/setup installs for the host, the product's libraries and the tests'.
        with open(os.path.join(ARGS.source, ".ci", "setup")) as f:
            setup = f.read()
        libs = re.search(r"# libraries the product links\n(.*?)\n *#", setup, re.S).group(1).split()
        libs += re.search(r"# tests and benchmarks\n(.*?)\n *#", setup, re.S).group(1).split()
        with open(os.path.join(ARGS.source, "toolchains", "make-sysroot.sh")) as f:
            script = f.read()
        listed = re.search(r"\ntarget_packages=\((.*?)\)", script, re.S).group(1).split()
        missing = [p for p in libs if p.endswith("-dev") and p not in listed]
        self.assertEqual(missing, [], "toolchains/make-sysroot.sh's sysroot list lacks these")


class Cameras(unittest.TestCase):
    """The board's cameras, as far as a machine without any can show them (the V4L2 paths are tested
    against an in-process driver in test_v4l2.cpp)."""

    def test_devices_lists_the_video_nodes_or_says_there_are_none(self):
        with tempfile.TemporaryDirectory() as d:
            r = roomsense("devices", "--dev", d)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("V4L2: no video nodes (" + d + "/video*)", r.stdout)
            # A node that is not a V4L2 device is said to be one line, not a crash.
            open(os.path.join(d, "video3"), "w").close()
            r = roomsense("devices", "--dev", d)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("V4L2: 1 video node", r.stdout)
            self.assertIn(os.path.join(d, "video3") + ": VIDIOC_QUERYCAP:", r.stdout)
        self.assertIn("libcamera", roomsense("devices").stdout)

    def test_v4l2_without_a_calibration_or_a_camera_is_one_line(self):
        line = one_line_error(self, roomsense("run", "--set", "source=v4l2"))
        self.assertIn("calibration.path", line)
        with tempfile.TemporaryDirectory() as d:
            sim = os.path.join(d, "sim")
            self.assertEqual(roomsense("simulate", "--seed", "1", "--out", sim).returncode, 0)
            line = one_line_error(self, roomsense("run", "--set", "source=v4l2", "--set",
                                                  "calibration.path=" + os.path.join(sim, "calib.yaml"), "--set",
                                                  "v4l2.left_device=" + os.path.join(d, "video9")))
            self.assertIn(os.path.join(d, "video9") + ": open: No such file or directory", line)

    def test_libcamera_is_a_module_loaded_only_when_chosen(self):
        # The firmware binary does not link libcamera (its threads); the module beside it does.
        needed = subprocess.run(["readelf", "-d", ARGS.roomsense], capture_output=True, text=True).stdout
        self.assertNotIn("libcamera", needed)
        module = os.path.join(os.path.dirname(ARGS.roomsense), "roomsense_libcamera.so")
        self.assertIn("libcamera", subprocess.run(["readelf", "-d", module], capture_output=True, text=True).stdout)
        with tempfile.TemporaryDirectory() as d:
            sim = os.path.join(d, "sim")
            self.assertEqual(roomsense("simulate", "--seed", "1", "--out", sim).returncode, 0)
            calib = "calibration.path=" + os.path.join(sim, "calib.yaml")
            # No camera here: one line (libcamera's own log lines held back), exit 2.
            line = one_line_error(self, roomsense("run", "--set", "source=libcamera", "--set", calib))
            self.assertIn("libcamera", line)
            line = one_line_error(self, roomsense("run", "--set", "source=libcamera", "--set", calib, "--set",
                                                  "libcamera.module=" + os.path.join(d, "none.so")))
            self.assertIn("none.so cannot be loaded", line)

    def test_a_recording_replays_as_the_loop_saw_it(self):
        sets = ["--set", "sim.width=160", "--set", "sim.height=120", "--set", "sim.motion=trajectory",
                "--set", "sim.odometry=true"]
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "rec")
            r = roomsense("record", "--out", out, "--frames", "4", *sets)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("4 pairs written to " + out, r.stderr)
            for f in ("calib.yaml", "cam0/data.csv", "cam1/data.csv", "odometry/data.csv"):
                self.assertTrue(os.path.isfile(os.path.join(out, f)), f)
            live = roomsense("run", "--frames", "4", "--json", "-", *sets)
            replayed = roomsense("replay", out, "--json", "-")
            self.assertEqual(live.returncode, 0, live.stderr)
            self.assertEqual(replayed.returncode, 0, replayed.stderr)
            volatile = {"timing_ms", "heap_allocs", "work_ms", "deadline_miss"}
            strip = lambda line: {k: v for k, v in json.loads(line).items() if k not in volatile}
            a = [strip(l) for l in live.stdout.splitlines()]
            b = [strip(l) for l in replayed.stdout.splitlines()]
            self.assertEqual(len(a), 4)
            self.assertEqual(a, b, "the replay of a recording sees what the loop saw")
            # A recording never overwrites one.
            line = one_line_error(self, roomsense("record", "--out", out, "--frames", "1", *sets))
            self.assertIn("not an empty directory", line)


class Run(unittest.TestCase):
    def test_run_on_the_simulated_camera(self):
        r = roomsense("run", "--frames", "5", "--json", "-", "--set", "sim.width=160", "--set", "sim.height=120")
        self.assertEqual(r.returncode, 0, r.stderr)
        frames = [json.loads(l) for l in r.stdout.splitlines()]
        self.assertEqual(len(frames), 5)
        self.assertTrue(all(f["valid"] for f in frames))
        self.assertEqual(frames[1]["t_ns"], 100000000)  # sim.frame_period_ms = 100
        for f in frames[3:]:
            if f["heap_allocs"] is not None:
                self.assertEqual(f["heap_allocs"], 0, f)
        self.assertIn("simulated camera, seed 1", r.stderr)
        self.assertIn(one_thread(), r.stderr)

    def test_run_replay_without_capture_says_which_key(self):
        line = one_line_error(self, roomsense("run", "--set", "source=replay"))
        self.assertIn("replay.path", line)

    def test_run_replays_the_configured_capture(self):
        with tempfile.TemporaryDirectory() as d:
            cap = make_capture(os.path.join(d, "cap"), "--frames", "3", "--size", "160x120")
            r = roomsense("run", "--set", "source=replay", "--set", "replay.path=" + cap, "--json", "-")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(len(r.stdout.splitlines()), 3)

    def test_sigint_stops_cleanly_with_a_summary(self):
        # The simulated camera never ends, so only the signal can stop the run, however slow the build
        # (a replay could run out of frames first under a sanitizer build).
        proc = subprocess.Popen(emulated(ARGS.roomsense, "run", "--json", "-"),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines = [proc.stdout.readline() for _ in range(3)]
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=scaled(60))
        self.assertEqual(proc.returncode, 0, err)
        lines += rest.splitlines()
        for l in lines:
            json.loads(l)
        m = re.findall(r"^roomsense: (\d+) frames, \d+ invalid", err, re.M)
        self.assertEqual(len(m), 1, err)
        n = int(m[0])
        self.assertGreaterEqual(n, 3)
        self.assertEqual(n, len(lines))
        self.assertIn("p50 ms", err)
        self.assertIn("roomsense: stopped by SIGINT", err)
        self.assertNotIn("the source ended", err)

    def test_sigusr1_prints_the_counters_and_the_loop_goes_on(self):
        proc = subprocess.Popen(emulated(ARGS.roomsense, "run", "--json", "-", "--set", "sim.width=160", "--set",
                                 "sim.height=120"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(2):
            proc.stdout.readline()
        proc.send_signal(signal.SIGUSR1)
        seen = 2
        while seen < 6:  # frames after the report: the loop went on
            json.loads(proc.stdout.readline())
            seen += 1
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=scaled(60))
        self.assertEqual(proc.returncode, 0, err)
        m = re.search(r"^roomsense: SIGUSR1 at frame (\d+): the counters so far; the loop goes on$", err, re.M)
        self.assertIsNotNone(m, err)
        self.assertEqual(len(re.findall(r"^roomsense: \d+ frames, \d+ invalid", err, re.M)), 2, err)
        self.assertIn("roomsense: stopped by SIGINT", err)

    def test_the_frame_budget_sheds_work_in_order_and_says_so(self):
        with tempfile.TemporaryDirectory() as d:
            cap = os.path.join(d, "drive")
            self.assertEqual(roomsense("simulate", "--seed", "31", "--frames", "11", "--out", cap, "--set",
                                       "sim.width=320", "--set", "sim.height=240", "--set",
                                       "sim.motion=trajectory").returncode, 0)
            # A replay keeps the whole pipeline by default (degrade.mode auto): its figures must not
            # depend on the machine, however slow.
            r = roomsense("replay", cap, "--json", "-", "--set", "budget_ms=1")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual({json.loads(l)["degrade"] for l in r.stdout.splitlines()}, {0})
            self.assertNotIn("roomsense: degrade:", r.stderr)
            # On, with a budget no frame keeps: one level per frame, then every other frame skipped.
            r = roomsense("replay", cap, "--json", "-", "--set", "budget_ms=1", "--set", "degrade.mode=on")
            self.assertEqual(r.returncode, 0, r.stderr)
            frames = [json.loads(l) for l in r.stdout.splitlines()]
            # (the first 3 frames, telemetry.warmup_frames, are not held against it)
            self.assertEqual([f["degrade"] for f in frames], [0, 0, 0, 0, 1, 2, 3, 4, 4, 4, 4])
            self.assertIn("segment", frames[3]["timing_ms"])
            self.assertNotIn("segment", frames[4]["timing_ms"])
            self.assertNotIn("walls", frames[4])  # a shed stage writes no fields
            self.assertIn("filter", frames[4]["timing_ms"])
            self.assertNotIn("filter", frames[5]["timing_ms"])
            self.assertEqual([f["valid"] for f in frames[7:]], [False, True, False, True])
            self.assertEqual(frames[7]["reason"], "skipped to keep the frame budget (degrade level 4)")
            # Half-resolution matching still gives depth and a room.
            self.assertGreater(frames[6]["depth"]["dense_fraction"], 0.5)
            self.assertTrue(frames[6]["room"]["walls"] or frames[6]["room"]["floor"])
            self.assertIn("roomsense: degrade: frames at level 0: 4, 1: 1, 2: 1, 3: 1, 4: 4; 2 skipped", r.stderr)
            # Room to spare: the whole pipeline throughout.
            r = roomsense("replay", cap, "--json", "-", "--set", "budget_ms=10000", "--set", "degrade.mode=on")
            self.assertEqual({json.loads(l)["degrade"] for l in r.stdout.splitlines()}, {0})

    def test_realtime_steps_not_permitted_are_one_warning_each(self):
        # CPU 1023 is on no machine here: a warning, and the run goes on.
        r = roomsense("run", "--frames", "1", "--set", "sim.width=160", "--set", "sim.height=120",
                      "--set", "realtime.cpu=1023")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("roomsense: realtime: warning: not pinned to CPU 1023", r.stderr)


def main():
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--roomsense", required=True)
    p.add_argument("--make-capture", required=True)
    p.add_argument("--data", required=True)
    p.add_argument("--source", required=True)
    # A cross build's tests: the emulator command (e.g. "qemu-aarch64 -L SYSROOT") and how much longer
    # than natively the timeouts are.
    p.add_argument("--emulator", default="")
    p.add_argument("--timeout-scale", type=float, default=1.0)
    ARGS, rest = p.parse_known_args()
    result = unittest.main(argv=[sys.argv[0]] + rest, exit=False, verbosity=2).result
    failed = len(result.failures) + len(result.errors)
    print("cli: %d passed, %d failed, %d skipped" % (result.testsRun - failed - len(result.skipped), failed,
                                                      len(result.skipped)))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
