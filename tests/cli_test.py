#!/usr/bin/env python3
"""The roomsense command line end to end, as integrators, test engineers and CI call it."""
import argparse
import json
import os
import re
import signal
import struct
import subprocess
import sys
import tempfile
import time
import unittest

ARGS = None

# Keys every per-frame JSON line carries (CONTRACT.md), whatever stages exist.
FRAME_KEYS = {"frame", "t_ns", "valid", "timing_ms", "budget_ms", "deadline_miss"}


def roomsense(*argv, timeout=120):
    return subprocess.run([ARGS.roomsense, *argv], capture_output=True, text=True, timeout=timeout)


def make_capture(path, *extra):
    subprocess.run([ARGS.make_capture, path, *extra], check=True, capture_output=True, timeout=120)
    return path


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


def png_bit_depth(path):
    with open(path, "rb") as f:
        return f.read(25)[24]


def euroc():
    return os.path.join(ARGS.data, "euroc_v1_01_easy")


def need_data(test):
    if not os.path.isdir(ARGS.data):
        test.skipTest("shared data not found")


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
            self.assertNotIn("room", f)  # no room stage yet: nothing invented
            if i >= 3 and f["heap_allocs"] is not None:  # telemetry.warmup_frames = 3
                self.assertEqual(f["heap_allocs"], 0, f)
        self.assertEqual(frames[0]["t_ns"], 1403715273262142976)
        self.assertIn("roomsense: threads: 1", r.stderr)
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
            self.assertIn("--labels", r.stderr)
            for i in range(2):
                for name in ("rectified_left.png", "rectified_right.png", "disparity.png", "disparity_filtered.png",
                             "depth_dense.png", "regions.png", "wall_mask.png"):
                    self.assertEqual(png_size(os.path.join(out, "%06d" % i, name)), (200, 150))
                for name in ("disparity.png", "disparity_filtered.png", "depth_dense.png", "regions.png"):
                    self.assertEqual(png_bit_depth(os.path.join(out, "%06d" % i, name)), 16, name)
                self.assertEqual(png_bit_depth(os.path.join(out, "%06d" % i, "wall_mask.png")), 8)
            self.assertFalse(os.path.exists(os.path.join(d, "labels")))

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
        self.assertIn("roomsense: threads: 1", r.stderr)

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
        need_data(self)
        # At the capture's own pace (20 Hz) the 40 frames take 2 s; stop after the third line.
        proc = subprocess.Popen([ARGS.roomsense, "replay", euroc(), "--json", "-", "--set", "replay.realtime=true"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines = [proc.stdout.readline() for _ in range(3)]
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 0, err)
        lines += rest.splitlines()
        for l in lines:
            json.loads(l)
        m = re.findall(r"^roomsense: (\d+) frames, \d+ invalid", err, re.M)
        self.assertEqual(len(m), 1, err)
        n = int(m[0])
        self.assertGreaterEqual(n, 3)
        self.assertLess(n, 40)
        self.assertEqual(n, len(lines))
        self.assertIn("p50 ms", err)


def main():
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--roomsense", required=True)
    p.add_argument("--make-capture", required=True)
    p.add_argument("--data", required=True)
    p.add_argument("--source", required=True)
    ARGS, rest = p.parse_known_args()
    result = unittest.main(argv=[sys.argv[0]] + rest, exit=False, verbosity=2).result
    failed = len(result.failures) + len(result.errors)
    print("cli: %d passed, %d failed, %d skipped" % (result.testsRun - failed - len(result.skipped), failed,
                                                      len(result.skipped)))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
