"""NhwmmContactPlant as an outside user meets it: the .fmu alone loads in a clean
process (it carries libmujoco beside its binary), non-physical contact parameters are
refused at fmi2SetReal or fmi2ExitInitializationMode with a clear message, a step
shorter than MuJoCo's is taken, and a MuJoCo warning fails the step instead of giving
NaN outputs, through the FMI logger only: nothing on standard error, no
MUJOCO_LOG.TXT (docs/contact.md)."""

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


HOSTILE_RUN = r"""
import sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
vr = {v.name: v.valueReference for v in md.modelVariables}
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(sys.argv[1]),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
for name in ["caster_r", "r"]:
    try:
        s.setReal([vr[name]], [1e200])
        sys.exit(name + " = 1e200 accepted")
    except FMICallException:
        pass
s.exitInitializationMode()
s.setReal([vr["tau_R"], vr["tau_L"]], [1e15, -1e15])
try:
    s.doStep(0.0, 1e-3)
    sys.exit("the unstable step was accepted")
except FMICallException:
    pass
s.freeInstance()
print("ok")
"""


def test_mujoco_writes_nothing_outside_the_fmi_logger(contact_plant, tmp_path):
    """What used to end the process (caster_r = 1e200: MuJoCo's error handler calls
    exit) is refused, and MuJoCo's warning of an unstable step reaches neither
    standard error nor MUJOCO_LOG.TXT in the working directory (MuJoCo's default log
    handler writes both)."""
    script = tmp_path / "run.py"
    script.write_text(HOSTILE_RUN)
    work = tmp_path / "work"
    work.mkdir()
    p = subprocess.run([sys.executable, str(script), str(contact_plant.path)],
                       capture_output=True, text=True, cwd=work)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.strip().endswith("ok"), p.stdout
    assert p.stderr == "", p.stderr
    assert list(work.iterdir()) == []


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
    "name, value, call, words",
    [
        ("mu", -0.5, "fmi2SetReal", "mu = -0.5 lies outside its declared range [0, 100]"),
        ("solref_timeconst", 0.0, "fmi2ExitInitializationMode",
         "zero or negative contact stiffness"),
        ("max_substep", 0.0, "fmi2SetReal",
         "max_substep = 0 lies outside its declared range [0.000001, 0.001]"),
        ("max_substep", 2e-3, "fmi2SetReal", "outside its declared range"),
        ("solref_timeconst", 1e-4, "fmi2ExitInitializationMode", "below 2 max_substep"),
        ("caster_r", 1e200, "fmi2SetReal",
         "caster_r = 1e200 lies outside its declared range [0.001, 2]"),
        ("r", -1e300, "fmi2SetReal", "r = -1e300 lies outside its declared range [0.005, 2]"),
    ],
)
def test_non_physical_contact_parameters_are_refused(contact_plant, name, value, call, words):
    log = Log()
    s = contact_plant.slave("bad", log=log)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if call == "fmi2SetReal":
        with pytest.raises(FMICallException):
            s.setReal([contact_plant.vr[name]], [value])
    else:
        s.setReal([contact_plant.vr[name]], [value])
        with pytest.raises(FMICallException):
            s.exitInitializationMode()
    assert words in log.text(), log.text()
    assert call in log.text(), log.text()


def test_a_step_shorter_than_the_mujoco_step_is_one_mujoco_step(contact_plant):
    """OMSimulator ends a run whose time is a sum of steps with what is left, e.g.
    1e-13 s: a step shorter than max_substep (0.1 ms) is one MuJoCo step of its
    length."""
    log = Log()
    r = Run(contact_plant, "short", log=log)
    t = 0.0
    for h in [5e-5, 1e-13, H, 1e-13]:
        out = r.step(t, h, [0.3, 0.1, 0.0, 0.0, 0.0, 0.0])
        t += h
        assert all(math.isfinite(x) for x in out), out
    assert "MuJoCo" not in log.text(), log.text()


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
