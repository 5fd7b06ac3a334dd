#!/usr/bin/python3
"""roomsense_budget_eval: the frame budget on a loaded core.

usage: budget_eval.py ROOMSENSE CAPTURE [--budget-ms B] [--frames N] [--cpu C] [--hog-seconds S] [--set KEY=VALUE ...]

Replays CAPTURE with the loop pinned to CPU C (realtime.cpu) and the frame budget on (degrade.mode=on),
three times: alone; with a CPU hog (a busy loop in another process) pinned to the same CPU; and with the
hog but degradation off, for comparison. Each run prints its frames, the loop's work per frame (total
less acquire: what the budget holds) as p50 / p99 / max, the deadline misses, the frames at each level
and the frames skipped, and whether p99 <= the budget. The hog is killed when its run ends, and after
S seconds at the latest. Also the first frame's work against the median (the start-up's warm start).
Not a test: timings depend on the machine; the numbers go to docs/results.md.
"""
import argparse, json, os, signal, statistics, subprocess, sys, tempfile, threading


def quantile(values, q):
    v = sorted(values)
    return v[min(len(v) - 1, int(q * len(v)))]


def start_hog(cpu, seconds):
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"],
                           preexec_fn=lambda: os.sched_setaffinity(0, {cpu}))
    timer = threading.Timer(seconds, hog.kill)  # bounded in time whatever happens to the run
    timer.daemon = True
    timer.start()
    return hog, timer


def run(args, label, degrade, hog):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "frames.jsonl")
        cmd = [args.roomsense, "replay", args.capture, "--json", out, "--set", "budget_ms=%g" % args.budget_ms,
               "--set", "degrade.mode=" + degrade, "--set", "realtime.cpu=%d" % args.cpu]
        if args.frames:
            cmd += ["--frames", str(args.frames)]
        for s in args.set:
            cmd += ["--set", s]
        h = start_hog(args.cpu, args.hog_seconds) if hog else None
        try:
            r = subprocess.run(cmd, capture_output=True, text=True)
        finally:
            if h:
                h[0].kill()
                h[0].wait()
                h[1].cancel()
        if r.returncode != 0:
            sys.exit("budget_eval: %s failed: %s" % (" ".join(cmd), r.stderr.strip()[-400:]))
        frames = [json.loads(l) for l in open(out)]
    processed = [f for f in frames if f["valid"]]
    work = [f["work_ms"] for f in frames]
    levels = [0] * 5
    for f in frames:
        levels[f["degrade"]] += 1
    skipped = sum(1 for f in frames if f.get("reason", "").startswith("skipped to keep"))
    misses = sum(f["deadline_miss"] for f in frames)
    p99 = quantile(work, 0.99)
    print("%-28s frames %4d  work p50 %6.1f  p99 %6.1f  max %6.1f ms  misses %3d  levels %s  skipped %3d  "
          "p99 <= budget: %s" % (label, len(frames), statistics.median(work), p99, max(work), misses,
                                 "/".join(str(n) for n in levels), skipped, "yes" if p99 <= args.budget_ms else "NO"))
    return frames


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    p.add_argument("roomsense")
    p.add_argument("capture")
    p.add_argument("--budget-ms", type=float, default=100)
    p.add_argument("--frames", type=int, default=0)
    p.add_argument("--cpu", type=int, default=0)
    p.add_argument("--hog-seconds", type=float, default=900)
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    print("budget %g ms, loop and hog on CPU %d" % (args.budget_ms, args.cpu))
    alone = run(args, "alone, degrade on", "on", False)
    run(args, "with the hog, degrade on", "on", True)
    run(args, "with the hog, degrade off", "off", True)
    work = [f["work_ms"] for f in alone]
    print("first frame's work %.1f ms, median %.1f ms: %.2fx" % (work[0], statistics.median(work[1:]),
                                                                 work[0] / statistics.median(work[1:])))


if __name__ == "__main__":
    main()
