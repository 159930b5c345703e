"""The Rust Gauss-Seidel master (`nhwmm run`) reproduced by an independent Python one
over fmpy's FMU2Slave (tests/python/fmpy_master.py): same FMUs, same scheme, the same
trajectories, torques and every other exchanged signal to 1e-9."""

import pathlib
import subprocess

import numpy as np
import pytest

import fmpy_master
import fmu_helpers


def read_csv(path):
    lines = [l for l in pathlib.Path(path).read_text().splitlines() if not l.startswith("#")]
    names = lines[0].split(",")
    data = np.array([[float(x) for x in l.split(",")] for l in lines[1:]])
    return {n: data[:, i] for i, n in enumerate(names)}


@pytest.fixture(scope="module")
def rust_runs(nhwmm, tmp_path_factory):
    """`nhwmm run` of case 1 (5 s, both null-space controllers) and case 3 (2 s)."""
    out = {}
    for case, stop in ((1, 5), (3, 2)):
        d = tmp_path_factory.mktemp(f"case{case}")
        subprocess.run([nhwmm, "run", "--case", str(case), "--stop", str(stop), "--out", str(d)],
                       check=True, capture_output=True, text=True)
        for ns in ("kinematic", "dynamic"):
            # a run cut short names its files by its stop time (README "Case studies")
            out[(case, ns)] = (read_csv(d / f"{ns}-stop{stop}.csv"), stop)
    return out


@pytest.mark.parametrize("case,null_space", [(1, "kinematic"), (1, "dynamic"),
                                             (3, "kinematic"), (3, "dynamic")])
def test_python_master_reproduces_the_rust_master(rust_runs, controller_fmu, plant_fmu,
                                                  case, null_space):
    rust, stop = rust_runs[(case, null_space)]
    py, _ = fmpy_master.run(controller_fmu, plant_fmu, case=case, null_space=null_space,
                            stop=stop)
    assert len(py["time"]) == len(rust["time"]) == round(stop / 1e-3) + 1
    shared = [c for c in rust if c in py]
    # every column the Rust master wrote: inputs, torques, desired and estimated
    # points, plant states and points
    assert set(shared) == set(rust), set(rust) - set(py)
    worst = max(((np.max(np.abs(np.asarray(py[c]) - rust[c])), c) for c in shared))
    assert worst[0] <= 1e-9, worst
    for c in fmu_helpers.STATES + ["tau_R", "tau_L", "tau_1", "tau_2", "x_e", "y_e", "x_a", "y_a"]:
        assert f"NhwmmPlant.{c}" in shared
    # and the run tracks: the end-effector within 1e-6 m of its path after 2 s
    t = rust["time"]
    ee = np.hypot(rust["NhwmmController.x_e_d"] - rust["NhwmmPlant.x_e"],
                  rust["NhwmmController.y_e_d"] - rust["NhwmmPlant.y_e"])
    if stop > 2:
        assert ee[t >= 2].max() < 1e-6
