#!/usr/bin/python3
"""The whole-step targets of issue 5 in units of the plain clip, measured in one process.

The issue names its machine by a baseline: "a plain Sutherland-Hodgman clip gives about
90 ns" on the overlap workload there. Its one-core step targets, 10 M particle-steps/s at
400 grains and 5 M/s at 40,000, are 100 ns and 200 ns per particle-step: 1.11 and 2.22
clips. This runs BM_OverlapSutherlandHodgman and BM_Step/SIDE/1 in one polydem_bench
process, their repetitions interleaved at random (Google Benchmark's
--benchmark_enable_random_interleaving), and reports each step's cost in clips and the
rate that cost would give on the issue's machine. A slow or busy host slows both alike;
only the ratio is compared with the target (docs/performance.md, "The step against the
clip").

Usage: step_against_clip.py [--bench PATH] [--repetitions N] [--sides 20,200] [--json FILE]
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
    ap.add_argument("--repetitions", type=int, default=7)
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
    if a.repetitions < 1:
        sys.exit("step_against_clip: --repetitions: must be at least 1")
    if not os.access(a.bench, os.X_OK):
        sys.exit(f"step_against_clip: --bench: '{a.bench}' is not an executable (build first)")

    steps = "|".join(f"^BM_Step/{s}/1/" for s in sides)
    cmd = [a.bench, f"--benchmark_filter=^{CLIP}$|{steps}", f"--benchmark_repetitions={a.repetitions}",
           "--benchmark_enable_random_interleaving=true", "--benchmark_format=json"]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"step_against_clip: {' '.join(cmd)} failed ({run.returncode}):\n{run.stderr}")
    out = json.loads(run.stdout)
    if a.json:
        with open(a.json, "w") as f:
            f.write(run.stdout)

    # Per repetition: the clip's time per pair [ns], each step's time per particle-step [ns].
    clip, step = {}, {s: {} for s in sides}
    for b in out["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        r = b["repetition_index"]
        if b["name"] == CLIP:
            clip[r] = b["time_per_pair"] * 1e9
        for s in sides:
            if b["name"].startswith(f"BM_Step/{s}/1/"):
                step[s][r] = 1e9 / b["items_per_second"]
    if len(clip) != a.repetitions or any(len(step[s]) != a.repetitions for s in sides):
        sys.exit("step_against_clip: the benchmark output lacks repetitions (filter or version mismatch)")

    ctx = out["context"]
    print(f"host {ctx.get('host_name')}, {ctx.get('num_cpus')} CPUs, {ctx.get('date')}, "
          f"{a.repetitions} repetitions interleaved at random")
    print(f"plain clip: {min(clip.values()):.1f}-{max(clip.values()):.1f} ns/pair "
          f"(median {statistics.median(clip.values()):.1f}; the issue's machine: {ISSUE_CLIP_NS:.0f})")
    print("| scene | ns per particle-step | clips per particle-step (median; range) | target | "
          "rate at the issue's 90 ns clip (median) | target met |")
    print("|---|---|---|---|---|---|")
    ok = True
    for s in sides:
        ratios = [step[s][r] / clip[r] for r in clip]
        med = statistics.median(ratios)
        target = 1e9 / TARGET_RATE[s] / ISSUE_CLIP_NS
        met = med <= target
        ok = ok and met
        print(f"| BM_Step/{s}/1 ({s * s} grains) | {min(step[s].values()):.1f}-{max(step[s].values()):.1f} | "
              f"{med:.2f}; {min(ratios):.2f}-{max(ratios):.2f} | <= {target:.2f} | "
              f"{1e3 / (med * ISSUE_CLIP_NS):.2f} M/s | {'yes' if met else 'no'} |")
    print("all targets met" if ok else "not every target met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
