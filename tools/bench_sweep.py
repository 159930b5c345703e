"""Throughput of nhwmm.sweep on Dask (docs/benchmarks.md, section "Sweeps").

.venv/bin/python tools/bench_sweep.py [--study data/studies/montecarlo.toml]
                                                           [--tasks 64] [--workers 1 2] [--repeat 3]

Runs the first ``--tasks`` tasks of a study on a fresh LocalCluster of each worker
count (into a temporary table, thrown away), ``--repeat`` times, and prints per
worker count the median wall time and runs/s, the scaling ratio against one
worker, and where a task's time goes: the master's stepping (``run.stepping_s``,
measured by the Rust master), the rest of ``nhwmm.run`` (reset, start values,
metrics, the recording to numpy), and what Dask adds per task (wall x workers /
tasks - mean run time). Cluster start-up (spawning the workers, shipping the
FMUs) is timed apart: it is paid once per sweep.
"""

import argparse
import pathlib
import statistics
import sys
import tempfile
import time

from nhwmm import sweep

REPO = pathlib.Path(__file__).resolve().parents[1]


def one(tasks, workers, dist):
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(cluster)
    # warm: ship the FMUs and load them once per worker (a sweep pays this once)
    client.register_plugin(sweep._plugin_class()(dist), name=sweep.ShipFmus.name)
    warm = client.map(sweep._dask_task, tasks[:workers], key=[f"warm-{i}" for i in range(workers)], pure=False)
    client.gather(warm)
    startup = time.perf_counter() - t0
    rows = []
    with tempfile.TemporaryDirectory() as d:
        t1 = time.perf_counter()
        sweep.run_sweep(tasks, sweep.Table(d), dist, client=client, progress=False, on_row=rows.append)
        wall = time.perf_counter() - t1
    client.close()
    cluster.close()
    return startup, wall, rows


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--study", default=str(REPO / "data" / "studies" / "montecarlo.toml"))
    p.add_argument("--tasks", type=int, default=64)
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--dist", default=str(REPO / "dist"))
    a = p.parse_args()
    tasks = sweep.expand(sweep.load_study(a.study), sweep.read_variables(a.dist))[: a.tasks]
    print(f"{a.study}: {len(tasks)} tasks, workers {a.workers}, {a.repeat} repeats (medians)")
    base = None
    for w in a.workers:
        res = [one(tasks, w, a.dist) for _ in range(a.repeat)]
        wall = statistics.median(r[1] for r in res)
        startup = statistics.median(r[0] for r in res)
        run_s = statistics.median(statistics.mean(x["run_s"] for x in r[2]) for r in res)
        step_s = statistics.median(statistics.mean(x.get("run.stepping_s", float("nan")) for x in r[2]) for r in res)
        rate = len(tasks) / wall
        base = base or rate
        dask_per_task = wall * w / len(tasks) - run_s
        print(
            f"workers {w}: {wall:.2f} s for {len(tasks)} runs = {rate:.2f} runs/s (x{rate / base:.2f} of 1 worker); "
            f"start-up {startup:.2f} s; per task: run {1e3 * run_s:.1f} ms (stepping {1e3 * step_s:.1f} ms, "
            f"rest of nhwmm.run {1e3 * (run_s - step_s):.1f} ms), Dask and the client {1e3 * dask_per_task:.1f} ms"
        )


if __name__ == "__main__":
    main()
