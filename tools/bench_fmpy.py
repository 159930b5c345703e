"""Microseconds per communication step of an fmpy FMU2Slave master loop.

PLANT.fmu is NhwmmPlant.fmu or NhwmmContactPlant.fmu (the same interface, more
outputs: every Real output is read).

Each step sets the 6 inputs, calls fmi2DoStep(t_k, 1 ms) and reads every output, the
loop a Python master runs. The same loop on NhwmmFloor.fmu (NhwmmPlant's interface,
physics that do nothing) measures what fmpy, ctypes and the FMI layer cost; the
difference is the plant's physics.

usage: bench_fmpy.py [--steps 20000] [--repeat 7] PLANT.fmu [FLOOR.fmu]
"""

import argparse
import math
import statistics
import sys
import tempfile
import time

import fmpy
from fmpy.fmi2 import FMU2Slave

INPUTS = ["tau_R", "tau_L", "tau_1", "tau_2", "F_x", "F_y"]
H = 1e-3


def loop_us_per_step(path, steps, unzipdir):
    md = fmpy.read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr[n] for n in INPUTS]
    outs = [v.valueReference for v in md.modelVariables
            if v.causality == "output" and v.type == "Real"]
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    # bounded torques, precomputed so the loop measures only the master's FMI calls
    u = [[0.3 * w, 0.1 * w, 0.05 * w, -0.02 * w, 0.0, 0.0]
         for w in (math.sin(2 * math.pi * k * H) for k in range(steps))]
    start = time.perf_counter()
    for k in range(steps):
        s.setReal(ins, u[k])
        s.doStep(k * H, H)
        s.getReal(outs)
    elapsed = time.perf_counter() - start
    s.terminate()
    s.freeInstance()
    return elapsed / steps * 1e6, len(outs)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("plant")
    ap.add_argument("floor", nargs="?")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args()
    results = {}
    for label, path in (("NhwmmPlant", a.plant), ("NhwmmFloor", a.floor)):
        if path is None:
            continue
        with tempfile.TemporaryDirectory() as d:
            unzipdir = fmpy.extract(path, unzipdir=d)
            loop_us_per_step(path, 1000, unzipdir)  # warm-up
            runs = []
            for _ in range(a.repeat):
                us, n_out = loop_us_per_step(path, a.steps, unzipdir)
                runs.append(us)
        results[label] = statistics.median(runs)
        print(f"{label}: median {results[label]:.2f} us/step over {a.repeat} runs of {a.steps} steps "
              f"(set 6 inputs, doStep, get {n_out} outputs); runs: "
              + ", ".join(f"{x:.2f}" for x in runs))
    if len(results) == 2:
        p, f = results["NhwmmPlant"], results["NhwmmFloor"]
        print(f"ratio plant/floor = {p / f:.2f}; plant - floor = {p - f:.2f} us/step (the physics)")
    print(f"python {sys.version.split()[0]}, fmpy {fmpy.__version__}")


if __name__ == "__main__":
    main()
