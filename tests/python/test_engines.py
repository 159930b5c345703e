"""Every SSP in dist/ run by two third-party co-simulation engines, as their users
run them (docs/cosimulation.md section 5), to the stop time of its
``ssd:DefaultExperiment``, and compared with ``nhwmm run --master jacobi`` of the
same case and settings:

- Ecos (``ecospy``, https://github.com/Ecos-platform/ecos): ``EcosSimulation(step,
  ssp_path=...)``, ``init()``, ``step()``;
- libcosim of the Open Simulation Platform (``libcosimpy``): ``CosimExecution.
  from_ssp_file(ssp, step)`` with its times in integer nanoseconds, a last-value
  observer, ``step()``.

Both are Jacobi masters and initialize as ``nhwmm run --master jacobi`` does in
effect: every FMU's outputs after ``fmi2ExitInitializationMode`` are set on the
inputs they feed before the first step (both also exchange outputs read in
initialization mode first, which changes no FMU's state: the controller's and the
plant's state at the exit depends on their parameters alone, docs/cosimulation.md
section 1). What differs is time: Ecos passes t as a running sum of h (at most
3.4e-12 s off k h), libcosim h as a difference of nanosecond times (up to 3.6e-15 s
off 1e-3), which the closed loop carries into the torques at 1e-10. So the bound is
1e-9 on every output connector at every step (measured maxima: docs/cosimulation.md
section 5).

The SSPs' FMUs run at their defaults, i.e. case 1 with the dynamic null space,
odometry and estimated rates: ``nhwmm run --case 1 --null-space dynamic --sensing
encoders`` (ideal boards; the HIL systems' boards allow encoders only). After
step ``j`` (from ``t_{j-1}`` to ``t_j``) an engine holds the plant's state at
``t_j`` (row ``j`` of nhwmm's CSV) and the controller's and gateway's outputs of
``doStep(t_{j-1})`` (row ``j - 1``).
"""

import pathlib
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from conftest import dist_file

#: (archive, nhwmm run's options for the same system)
SYSTEMS = [
    ("NhwmmVP.ssp", ["--boards", "ideal", "--sensing", "encoders"]),
    ("NhwmmHIL.ssp", ["--boards", "emulated"]),
    ("NhwmmVP-contact.ssp", ["--boards", "ideal", "--sensing", "encoders", "--plant", "contact"]),
    ("NhwmmHIL-contact.ssp", ["--boards", "emulated", "--plant", "contact"]),
]
#: the bound on |engine - nhwmm run --master jacobi| over every output and step
BOUND = 1e-9
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
}


class System:
    """What an SSD says: the system's name, its components' output connectors
    (name, is Boolean) and the default experiment's stop time."""

    def __init__(self, path: str):
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("SystemStructure.ssd"))
        system = root.find("ssd:System", NS)
        self.name = system.get("name")
        self.outputs = {}
        for comp in system.find("ssd:Elements", NS):
            self.outputs[comp.get("name")] = [
                (c.get("name"), c.find("ssc:Boolean", NS) is not None)
                for c in comp.find("ssd:Connectors", NS)
                if c.get("kind") == "output"
            ]
        experiment = root.find("ssd:DefaultExperiment", NS)
        self.stop = float(experiment.get("stopTime"))
        self.step = 1e-3

    @property
    def steps(self) -> int:
        return round(self.stop / self.step)

    def columns(self):
        """(component, variable, is Boolean) of every output connector."""
        return [(c, n, b) for c, outs in self.outputs.items() for n, b in outs]


def nhwmm_jacobi(nhwmm: str, options: list, stop: float, out: pathlib.Path):
    """The CSV of `nhwmm run --master jacobi` (one variant): (columns, rows)."""
    subprocess.run(
        [nhwmm, "run", "--case", "1", "--null-space", "dynamic", "--master", "jacobi",
         "--stop", repr(stop), "--out", str(out), *options],
        check=True, stdout=subprocess.DEVNULL,
    )
    [csv] = out.rglob("*.csv")  # the one variant's, wherever the run puts it under out
    lines = [l for l in csv.read_text().splitlines() if not l.startswith("#")]
    return lines[0].split(","), np.loadtxt(lines[1:], delimiter=",", ndmin=2)


def reference(sys: System, nhwmm: str, options: list, tmp: pathlib.Path):
    """nhwmm's values laid out as the engines record them: row j - 1 of the result
    = after step j; the plant's of row j, the sampled FMUs' of row j - 1."""
    names, rows = nhwmm_jacobi(nhwmm, options, sys.stop, tmp)
    assert rows.shape[0] == sys.steps + 1
    out = np.empty((sys.steps, len(sys.columns())))
    for i, (comp, var, _) in enumerate(sys.columns()):
        col = rows[:, names.index(f"{comp}.{var}")]
        plant = "Plant" in comp
        out[:, i] = col[1:] if plant else col[:-1]
    return out


def run_ecos(path: str, sys: System) -> np.ndarray:
    from ecospy import EcosSimulation

    ids = [(f"{c}::{n}", b) for c, n, b in sys.columns()]
    out = np.empty((sys.steps, len(ids)))
    with EcosSimulation(sys.step, ssp_path=path) as sim:
        sim.init()
        for j in range(sys.steps):
            sim.step()
            out[j] = [sim.get_bool(i) if b else sim.get_real(i) for i, b in ids]
        assert abs(sim.get_time() - sys.stop) < 1e-9, sim.get_time()
        sim.terminate()
    return out


def run_libcosim(path: str, sys: System) -> np.ndarray:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    # its default prints every FMI call (the FMUs' logCalls); the FMUs' warnings stay
    log_output_level(CosimLogLevel.WARNING)
    step_ns = round(sys.step * 1e9)  # libcosim's times are integer nanoseconds
    ex = CosimExecution.from_ssp_file(path, step_ns)
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {}
    for comp in sys.outputs:
        i = index[comp]
        refs[comp] = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    groups = []  # per component: (slave, reals (vr, column), booleans (vr, column))
    for comp, outs in sys.outputs.items():
        reals, bools = [], []
        for n, b in outs:
            col = sys.columns().index((comp, n, b))
            (bools if b else reals).append((refs[comp][n], col))
        groups.append((index[comp], reals, bools))
    out = np.empty((sys.steps, len(sys.columns())))
    for j in range(sys.steps):
        assert ex.step(), f"libcosim: step {j + 1} failed"
        for slave, reals, bools in groups:
            if reals:
                out[j, [c for _, c in reals]] = obs.last_real_values(slave, [v for v, _ in reals])
            if bools:
                out[j, [c for _, c in bools]] = obs.last_boolean_values(slave, [v for v, _ in bools])
    assert ex.status().current_time == sys.steps * step_ns
    ex.stop()
    return out


ENGINES = {"ecos": run_ecos, "libcosim": run_libcosim}

_references = {}


def reference_of(archive, sys, nhwmm, options, tmp):
    """`reference`, once per archive for both engines."""
    if archive not in _references:
        _references[archive] = reference(sys, nhwmm, options, tmp)
    return _references[archive]


def test_libcosims_step_sizes_count_as_whole_mujoco_steps():
    """libcosim passes h = t_{k+1} - t_k of its integer nanoseconds converted to
    seconds (as it logs it, e.g. fmi2DoStep(t = 19.996, h = 0.0010000000000012221)):
    from t = 8.001 s on that is more than 1e-12 relative off 1e-3, but within the
    1e-9 with which NhwmmContactPlant counts its MuJoCo steps per communication step
    (contact-plant/src/plant.rs, STEP_COUNT_TOLERANCE), so every step takes ten MuJoCo
    steps as in nhwmm run, and the contact runs agree to BOUND throughout."""
    k = np.arange(20001, dtype=np.int64) * 1_000_000
    h = np.diff(k / 1e9)
    rel = np.abs(h / 1e-3 - 1)
    assert (rel > 1e-12).any() and rel.max() < 1e-9


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("archive, options", SYSTEMS, ids=[a for a, _ in SYSTEMS])
def test_an_engine_runs_the_ssp_as_nhwmm_run_master_jacobi(engine, archive, options, nhwmm, tmp_path, capfd):
    path = dist_file(archive)
    sys = System(path)
    assert sys.stop == 20.0 and sys.name.replace("_", "").isalnum()
    got = ENGINES[engine](path, sys)
    # no FMU warned, at initialization or later: libcosim prints the FMUs' warnings
    # (before the gateway's angle inputs started at case 1's pose, the HIL systems
    # gave "initial outputs cannot be computed yet (initial arm configuration is
    # singular: q_2 = 0 rad ...)" here); Ecos prints none
    logged = capfd.readouterr()
    assert "status=warning" not in logged.out + logged.err, logged.err[:2000]
    want = reference_of(archive, sys, nhwmm, options, tmp_path)
    assert np.isfinite(got).all()
    cols = sys.columns()
    dev = np.abs(got - want)
    exact = sys.steps
    worst = np.unravel_index(np.argmax(dev[:exact]), dev[:exact].shape)
    comp, var, _ = cols[worst[1]]
    print(f"{engine} {archive}: max |deviation| {dev[:exact].max():.3e} over steps 1..{exact} ({comp}.{var}, step {worst[0] + 1})")
    assert dev[:exact].max() <= BOUND, (comp, var, worst[0] + 1, got[worst], want[worst])
    # the run tracks: not two runs agreeing on nothing happening
    col = {(c, n): i for i, (c, n, _) in enumerate(cols)}
    plant = next(c for c in sys.outputs if "Plant" in c)
    ee = np.hypot(got[:, col["NhwmmController", "x_e_d"]] - got[:, col[plant, "x_e"]],
                  got[:, col["NhwmmController", "y_e_d"]] - got[:, col[plant, "y_e"]])
    assert ee[-1] < 1e-2 < ee[0], (ee[0], ee[-1])
