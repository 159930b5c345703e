"""NhwmmContactPlant as an outside user meets it: the .fmu alone loads in a clean
process (it carries libmujoco beside its binary), non-physical contact parameters are
refused at fmi2ExitInitializationMode with a clear message, and a MuJoCo warning
fails the step instead of giving NaN outputs (docs/contact.md)."""

import math
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import Log, Run

H = 1e-3
HERE = pathlib.Path(__file__).resolve().parent

CLEAN_RUN = r"""
import math, sys
from fmpy import simulate_fmu
r = simulate_fmu(sys.argv[1], stop_time=0.2, output_interval=1e-3,
                 start_values={"tau_R": 0.3, "tau_L": 0.1}, output=["x_c", "N_R", "slipping"])
x, n = r["x_c"][-1], r["N_R"][-1]
assert math.isfinite(x) and x > r["x_c"][0], (x, r["x_c"][0])
assert n > 1.0, n
print("ok", x, n)
"""


def test_the_fmu_alone_loads_in_a_clean_process(contact_plant, tmp_path):
    with zipfile.ZipFile(contact_plant.path) as z:
        names = z.namelist()
    assert "binaries/linux64/NhwmmContactPlant.so" in names
    assert "binaries/linux64/libmujoco.so.3.17.0" in names
    fmu = tmp_path / "NhwmmContactPlant.fmu"
    shutil.copy(contact_plant.path, fmu)
    script = tmp_path / "run.py"
    script.write_text(CLEAN_RUN)
    # nothing but what Python itself needs: no LD_LIBRARY_PATH, no MUJOCO_* variables
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "LANG": "C.UTF-8"}
    assert not any(k.startswith("MUJOCO") or k == "LD_LIBRARY_PATH" for k in env)
    p = subprocess.run([sys.executable, str(script), str(fmu)], capture_output=True,
                       text=True, cwd=tmp_path, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.startswith("ok"), p.stdout


@pytest.mark.parametrize(
    "name, value, words",
    [
        ("mu", -0.5, "mu = -0.5: a friction coefficient cannot be negative"),
        ("solref_timeconst", 0.0, "zero or negative contact stiffness"),
        ("max_substep", 0.0, "max_substep = 0 s: MuJoCo's time step must be positive"),
        ("max_substep", -1e-4, "must be positive"),
        ("max_substep", 2e-3, "longer than the communication step"),
        ("solref_timeconst", 1e-4, "below 2 max_substep"),
    ],
)
def test_non_physical_contact_parameters_are_refused_at_exit_initialization(
    contact_plant, name, value, words
):
    log = Log()
    s = contact_plant.slave("bad", log=log)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    try:
        s.setReal([contact_plant.vr[name]], [value])
    except FMICallException:
        # a declared min = 0 already refuses a negative value at fmi2SetReal
        assert value < 0, log.text()
        assert name in log.text(), log.text()
        return
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert words in log.text(), log.text()
    assert "fmi2ExitInitializationMode" in log.text(), log.text()


def test_a_step_shorter_than_the_mujoco_step_is_refused(contact_plant):
    log = Log()
    r = Run(contact_plant, "short", log=log)
    with pytest.raises(FMICallException):
        r.s.doStep(0.0, 5e-5)
    assert "shorter than MuJoCo's time step" in log.text(), log.text()


def test_a_mujoco_warning_fails_the_step_and_gives_no_nan(contact_plant):
    log = Log()
    r = Run(contact_plant, "unstable", log=log)
    good = r.step(0.0, H, [0.3, 0.1, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(FMICallException) as e:
        r.step(H, H, [1e15, -1e15, 1e15, 0.0, 0.0, 0.0])
    assert "MuJoCo warning" in log.text(), log.text()
    assert "unstable" in log.text(), log.text()
    # the outputs are those before the failed step, all finite
    after = r.s.getReal(r.outputs)
    assert after == good
    assert all(math.isfinite(x) for x in after)
    del e
