"""Wall time of case 1 (20 s, 20,000 steps of 1 ms, NhwmmController + NhwmmPlant)
under a Gauss-Seidel master in Python over fmpy's FMU2Slave (tests/python/fmpy_master.py,
the Rust master's twin): the stepping loop alone (set inputs, doStep, get outputs
of both FMUs, no recording), median of several runs.

usage: bench_cosim_fmpy.py [--repeat 5] [--stop 20] CONTROLLER.fmu PLANT.fmu
"""

import argparse
import statistics
import sys

import pathlib

import fmpy

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "python"))
import fmpy_master  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("controller")
    ap.add_argument("plant")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--stop", type=float, default=20.0)
    a = ap.parse_args()
    fmpy_master.run(a.controller, a.plant, case=1, stop=1.0, record=False)  # warm-up
    for ns in ("kinematic", "dynamic"):
        runs = [fmpy_master.run(a.controller, a.plant, case=1, null_space=ns, stop=a.stop,
                                record=False)[1] for _ in range(a.repeat)]
        m = statistics.median(runs)
        steps = round(a.stop / fmpy_master.H)
        print(f"case 1 {ns}: stepping median {m * 1e3:.1f} ms for {steps} steps "
              f"({m / steps * 1e6:.2f} us/step, {a.stop / m:.0f}x real time); runs: "
              + ", ".join(f"{x * 1e3:.1f}" for x in runs) + " ms")
    print(f"python {sys.version.split()[0]}, fmpy {fmpy.__version__}")


if __name__ == "__main__":
    main()
