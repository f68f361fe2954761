#!/usr/bin/python3
"""The whole-step targets of issue 5 in units of the plain clip, measured in one process.

The issue names its machine by a baseline: "a plain Sutherland-Hodgman clip gives about
90 ns" on the overlap workload there. Its one-core step targets, 10 M particle-steps/s at
400 grains and 5 M/s at 40,000, are 100 ns and 200 ns per particle-step: 1.11 and 2.22
clips. Each run is one polydem_bench process that runs BM_OverlapSutherlandHodgman, then
BM_Step/SIDE/1; the ratio of a run's step to its clip is taken, and the median of the
runs' ratios is compared with the target, with the rate that cost would give on the
issue's machine. A host that runs slower slows both alike, so the ratio says more than
either rate (docs/performance.md, "The step against the clip").

Usage: step_against_clip.py [--bench PATH] [--runs N] [--sides 20,200] [--json FILE]
Pin it to one vCPU on a shared machine: taskset -c 0 /usr/bin/python3 bench/step_against_clip.py
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

ISSUE_CLIP_NS = 90.0  # the issue's machine: plain Sutherland-Hodgman clip per pair
TARGET_RATE = {20: 10e6, 200: 5e6}  # one core, particle-steps per second (issue 5)
CLIP = "BM_OverlapSutherlandHodgman"


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bench", default=os.path.join(here, "..", "build", "bench", "polydem_bench"))
    ap.add_argument("--runs", type=int, default=7, help="processes, one after another")
    ap.add_argument("--sides", default="20,200", help="BM_Step scenes (grains per side), comma separated")
    ap.add_argument("--json", help="also keep Google Benchmark's JSON output here")
    a = ap.parse_args()
    try:
        sides = [int(s) for s in a.sides.split(",")]
    except ValueError:
        sys.exit(f"step_against_clip: --sides: '{a.sides}' is not a comma-separated list of integers")
    for s in sides:
        if s not in TARGET_RATE:
            sys.exit(f"step_against_clip: --sides: no target for BM_Step/{s} (issue 5 names 20 and 200)")
    if a.runs < 1:
        sys.exit("step_against_clip: --runs: must be at least 1")
    if not os.access(a.bench, os.X_OK):
        sys.exit(f"step_against_clip: --bench: '{a.bench}' is not an executable (build first)")

    steps = "|".join(f"^BM_Step/{s}/1/" for s in sides)
    cmd = [a.bench, f"--benchmark_filter=^{CLIP}$|{steps}", "--benchmark_format=json"]
    # One process per run: the clip, then each step, within seconds of each other, so that
    # a host whose speed drifts slows a run's clip and steps alike.
    clip, step, runs = [], {s: [] for s in sides}, []
    for _ in range(a.runs):
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"step_against_clip: {' '.join(cmd)} failed ({run.returncode}):\n{run.stderr}")
        out = json.loads(run.stdout)
        runs.append(out)
        got = {}
        for b in out["benchmarks"]:
            if "error_message" in b:
                sys.exit(f"step_against_clip: {b['name']}: {b['error_message']}")
            # Wall time for both: BM_Step reports real time; the clip's counter is per CPU
            # second, so it is scaled by real/CPU time (a host that steals time slows both).
            if b["name"] == CLIP:
                got[CLIP] = b["time_per_pair"] * 1e9 * b["real_time"] / b["cpu_time"]  # ns per pair
            for s in sides:
                if b["name"].startswith(f"BM_Step/{s}/1/"):
                    got[s] = 1e9 / b["items_per_second"]  # ns per particle-step
        if CLIP not in got or any(s not in got for s in sides):
            sys.exit("step_against_clip: the benchmark output lacks a benchmark (filter or version mismatch)")
        clip.append(got[CLIP])
        for s in sides:
            step[s].append(got[s])
    if a.json:
        with open(a.json, "w") as f:
            json.dump(runs, f, indent=1)

    ctx = out["context"]
    print(f"host {ctx.get('host_name')}, {ctx.get('num_cpus')} CPUs, {ctx.get('date')}, "
          f"{a.runs} runs")
    print(f"plain clip: {min(clip):.1f}-{max(clip):.1f} ns/pair "
          f"(median {statistics.median(clip):.1f}; the issue's machine: {ISSUE_CLIP_NS:.0f})")
    print("| scene | ns per particle-step | clips per particle-step (median; range) | target | "
          "rate at the issue's 90 ns clip (median) | target met |")
    print("|---|---|---|---|---|---|")
    ok = True
    for s in sides:
        ratios = [t / c for t, c in zip(step[s], clip)]
        med = statistics.median(ratios)
        target = 1e9 / TARGET_RATE[s] / ISSUE_CLIP_NS
        met = med <= target
        ok = ok and met
        print(f"| BM_Step/{s}/1 ({s * s} grains) | {min(step[s]):.1f}-{max(step[s]):.1f} | "
              f"{med:.2f}; {min(ratios):.2f}-{max(ratios):.2f} | <= {target:.2f} | "
              f"{1e3 / (med * ISSUE_CLIP_NS):.2f} M/s | {'yes' if met else 'no'} |")
    print("all targets met" if ok else "not every target met")
    return 0  # a measurement, not a check: the verdict is in the table


if __name__ == "__main__":
    sys.exit(main())
