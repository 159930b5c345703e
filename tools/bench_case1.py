#!/usr/bin/env python3
"""Case 1's stepping time in the Rust master, one build against another.

    tools/bench_case1.py [--runs N] [--against DIST NHWMM] [DIST [NHWMM]]

Runs `NHWMM run --case 1 --no-output --dist DIST` N times (default 15) and prints,
per null-space variant, the median, the quartiles and the fastest run of the
stepping time that `nhwmm run` prints (docs/benchmarks.md, "Commands"). With
`--against`, the runs of the second build alternate with those of the first, run
for run, so that both see the same minutes of a machine whose speed drifts, and
the ratio of the medians (second / first) is printed too. DIST defaults to
dist/, NHWMM to target/release/nhwmm of this checkout.
"""

import argparse
import re
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINE = re.compile(r"^(\w+): \d+ steps in ([\d.]+) ms of stepping", re.M)


def run_once(nhwmm, dist):
    out = subprocess.run(
        [str(nhwmm), "run", "--case", "1", "--no-output", "--dist", str(dist)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=True,
    ).stdout
    found = {law: float(ms) for law, ms in LINE.findall(out)}
    if not found:
        sys.exit(f"no stepping time in the output of {nhwmm}:\n{out}")
    return found


def summary(times):
    q1, med, q3 = statistics.quantiles(times, n=4, method="inclusive")
    return med, f"median {med:.1f} ms (quartiles {q1:.1f}-{q3:.1f}, fastest {min(times):.1f})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dist", nargs="?", default=ROOT / "dist")
    ap.add_argument("nhwmm", nargs="?", default=ROOT / "target/release/nhwmm")
    ap.add_argument("--runs", type=int, default=15)
    ap.add_argument("--against", nargs=2, metavar=("DIST", "NHWMM"))
    a = ap.parse_args()
    builds = [(a.dist, a.nhwmm)] + ([tuple(a.against)] if a.against else [])
    times = [{} for _ in builds]
    for _ in range(a.runs):
        for (dist, nhwmm), t in zip(builds, times):
            for law, ms in run_once(nhwmm, dist).items():
                t.setdefault(law, []).append(ms)
    for law in times[0]:
        medians = []
        for (dist, _), t in zip(builds, times):
            med, text = summary(t[law])
            medians.append(med)
            print(f"{law:9} {dist}: {text}, {a.runs} runs")
        if len(medians) == 2:
            print(f"{law:9} ratio of the medians, second / first: {medians[1] / medians[0]:.3f}")


if __name__ == "__main__":
    main()
