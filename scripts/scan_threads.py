"""Two threads against one for the compiled range scan, by size: where splitting over the cores pays.

usage: python scripts/scan_threads.py [--rounds 61] [--lines 200]

For scans of 2,000 to 200,000 rays (the benchmark row's 5-obstacle world, poses jittered around
its scan pose), the wall clock of ``learn.scan.range_scan_compiled`` on 1 and on 2 threads, the two
interleaved (1 2, 2 1, …), every size split (``SPLIT_RAYS`` set to 0 for the run). Prints one line
per size with both medians and their ratio, and the load average before and after: under load the
second core is someone else's and two threads lose (docs/bench.md, "Both cores").
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from benchmarks.scenes import SCAN_POSE, five_obstacle_scene
from ispace_viz.core.backend import kernels, parallel
from ispace_viz.learn import scan

RAYS = (2_000, 4_000, 8_000, 16_000, 32_000, 64_000, 128_000, 200_000)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=61, help="timings of each thread count per size")
    ap.add_argument("--lines", type=int, default=200, help="scan lines Z per pose")
    args = ap.parse_args()
    if not kernels.enabled():
        print("numba is not available: nothing compiled to measure")
        return 1
    scene = five_obstacle_scene()
    rng = np.random.default_rng(0)
    scan.SPLIT_RAYS = 0
    print(f"load average {os.getloadavg()[0]:.2f} / {os.getloadavg()[1]:.2f} at start")
    for rays in RAYS:
        poses = np.array([SCAN_POSE]) + rng.normal(0.0, 0.05, (max(2, rays // args.lines), 3))
        scan.range_scan_compiled(poses, scene, args.lines)
        wall: dict[int, list[float]] = {1: [], 2: []}
        for r in range(args.rounds):
            for n in ((1, 2) if r % 2 == 0 else (2, 1)):
                with parallel.threads(n):
                    t0 = time.perf_counter()
                    scan.range_scan_compiled(poses, scene, args.lines)
                    wall[n].append(time.perf_counter() - t0)
        one, two = statistics.median(wall[1]), statistics.median(wall[2])
        print(f"{len(poses) * args.lines:8,d} rays: 1 thread {one * 1e6:9.1f} µs, 2 threads {two * 1e6:9.1f} µs "
              f"({one / two:.2f}×)")
    print(f"load average {os.getloadavg()[0]:.2f} at end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
