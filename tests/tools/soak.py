#!/usr/bin/python3
"""roomsense_soak: a long run of the loop, to show that nothing grows.

usage: soak.py ROOMSENSE CAPTURE [--frames N] [--every K] [--set KEY=VALUE ...]

Runs `ROOMSENSE replay CAPTURE` with replay.loop on (the capture over and over, times going on) for N
frames (20 000), the descriptor link to a pty that nobody reads (the link's queue fills and drops, as a
controller that stopped reading would make it), the JSON lines to a pipe this script reads. Every K
frames (1 000) it samples the process: resident memory (VmRSS), open file descriptors, threads, and the
heap allocations counted so far (the JSON's heap_allocs, summed). It prints one row per sample and
whether each column stayed flat after the first sample (RSS within 1 MiB; fds within one, the image a
replay is reading at the moment; threads and heap exactly). Not part
of CI (it takes minutes); its figures go to docs/results.md.
"""
import argparse, json, os, pty, subprocess, sys


def status(pid):
    fields = {}
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            key, _, value = line.partition(":")
            fields[key] = value.strip()
    return int(fields["VmRSS"].split()[0]), int(fields["Threads"])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    p.add_argument("roomsense")
    p.add_argument("capture")
    p.add_argument("--frames", type=int, default=20000)
    p.add_argument("--every", type=int, default=1000)
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    master, slave = pty.openpty()  # held open, never read
    link = os.ttyname(slave)
    cmd = [args.roomsense, "replay", args.capture, "--json", "-", "--link", link, "--frames", str(args.frames),
           "--set", "replay.loop=true", "--set", "link.status_every_frames=100"]
    for s in args.set:
        cmd += ["--set", s]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rows = []
    heap = 0
    heap_counted = True
    print("%8s %10s %6s %8s %12s" % ("frame", "RSS KiB", "fds", "threads", "heap allocs"))
    for n, line in enumerate(proc.stdout, 1):
        frame = json.loads(line)
        if frame["heap_allocs"] is None:
            heap_counted = False
        else:
            heap += frame["heap_allocs"]
        if n % args.every == 0:
            rss, threads = status(proc.pid)
            fds = len(os.listdir("/proc/%d/fd" % proc.pid))
            rows.append((n, rss, fds, threads, heap if heap_counted else None))
            print("%8d %10d %6d %8d %12s" % (n, rss, fds, threads, heap if heap_counted else "n/a"), flush=True)
    err = proc.stderr.read()
    proc.wait()
    os.close(master)
    os.close(slave)
    if proc.returncode != 0 or not rows:
        sys.exit("soak: the run failed (%d): %s" % (proc.returncode, err.strip()[-600:]))
    first = rows[0]
    flat_rss = all(abs(r[1] - first[1]) <= 1024 for r in rows)
    # A replay has the image it is reading open at times: one fd more at a sample is that, not a leak.
    fds = [r[2] for r in rows]
    flat_fds = max(fds) - min(fds) <= 1 and fds[-1] <= fds[0] + 1
    flat_threads = all(r[3] == first[3] for r in rows)
    flat_heap = heap_counted and all(r[4] == first[4] for r in rows)
    print("flat after frame %d: RSS %s (%+d KiB), fds %s, threads %s, heap %s" % (
        first[0], "yes" if flat_rss else "NO", rows[-1][1] - first[1], "yes" if flat_fds else "NO",
        "yes" if flat_threads else "NO", "yes" if flat_heap else ("NO" if heap_counted else "not counted")))
    for line in err.splitlines():
        if line.startswith("roomsense: link:") or "heap allocations" in line or " frames, " in line:
            print(line)


if __name__ == "__main__":
    main()
