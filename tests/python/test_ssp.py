"""dist/NhwmmVP.ssp and dist/NhwmmHIL.ssp (written by `nhwmm package`) run under
fmpy's SSP master, as an outside user runs them.

fmpy.ssp.simulation.simulate_ssp is a Jacobi master: every FMU steps on the others'
outputs of the previous step (one step of delay on each connection, docs/model.md §2),
its SSD parameter bindings are ignored (start values go in ``parameter_set``), and
every connector starts at 0.0: the first doStep of every FMU gets all-zero inputs,
not the others' initial outputs. For the controller that is a stretched arm at the
origin (q_1 = q_2 = 0) for one sample (with the boards between, three), then a
jump to the real angles. The controller does not act on a sample whose angles
jumped (faster than 100 rad/s) from the last one it acted on, here initialization's:
zero torques for it, a logged warning (controller/src/sample_check.rs), so the runs
go on with default parameters, on the contact plant too.

A row of simulate_ssp's result holds the outputs after the step from that row's
time: the plant's state at t_{k+1}, the controller's desired point at t_k. The
errors below pair the controller's row k with the plant's row k-1 (both at t_k).
"""

import nhwmm
import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import ParameterSet, Parameter, read_ssd

import fmpy_master  # its CASES and H: the cases table (cases.json)
from conftest import dist_dir, dist_file

CASE_1 = fmpy_master.CASES[1]


def parameters(**values):
    """A ParameterSet for simulate_ssp: names are '<component>.<variable>'."""
    return ParameterSet(parameters=[Parameter(name=k, value=v) for k, v in values.items()])


def errors(r, plant="NhwmmPlant"):
    """(t_k, end-effector error, look-ahead error) at the same t_k."""
    c, p = "NhwmmController.", plant + "."
    ee = np.hypot(r[c + "x_e_d"][1:] - r[p + "x_e"][:-1], r[c + "y_e_d"][1:] - r[p + "y_e"][:-1])
    la = np.hypot(r[c + "x_a_d"][1:] - r[p + "x_a"][:-1], r[c + "y_a_d"][1:] - r[p + "y_a"][:-1])
    return r["time"][1:], ee, la


def test_the_packages_validate_against_the_ssp_schema(vp_ssp, hil_ssp):
    for path, components in ((vp_ssp, {"NhwmmController", "NhwmmPlant"}),
                             (hil_ssp, {"NhwmmController", "NhwmmGateway", "NhwmmPlant"})):
        ssd = read_ssd(path, validate=True)
        assert {e.name for e in ssd.system.elements} == components
        inputs = [c for e in ssd.system.elements for c in e.connectors if c.kind == "input"]
        assert len(inputs) == len(ssd.system.connections)


def test_vp_runs_case_1_and_tracks(vp_ssp):
    """All default parameters (case 1, dynamic null space, odometry and estimated
    rates), so also fmpy's all-zero first inputs: the controller's rate estimator
    sees the jump to the real angles and restarts instead of spiking."""
    r = simulate_ssp(vp_ssp, stop_time=CASE_1["stop"], step_size=fmpy_master.H)
    assert len(r) == 20000
    assert not r["NhwmmController.fault"].any()
    t, ee, la = errors(r)
    assert ee[t >= 2].max() < 1e-6, ee[t >= 2].max()
    assert la[-1] < 1e-3 * la[0], (la[0], la[-1])
    assert la[t >= 10][0] < la[t >= 5][0] < la[t >= 2][0] < la[0]


def test_hil_runs_case_1_and_tracks(hil_ssp):
    """Default parameters: the emulated boards (quantization, one sample of encoder
    delay) and the Jacobi delays. Measured: end-effector 2.2e-4 m RMS after 2 s (the
    lag of encoder samples two steps old at 0.1 m/s), look-ahead 2.8e-4 m at 20 s."""
    r = simulate_ssp(hil_ssp, stop_time=CASE_1["stop"], step_size=fmpy_master.H)
    assert not r["NhwmmController.fault"].any()
    t, ee, la = errors(r)
    assert np.sqrt(np.mean(ee[t >= 2] ** 2)) < 1e-3
    assert ee[t >= 2].max() < 2e-3
    assert la[-1] < 0.1 * la[0], (la[0], la[-1])
    # the amplifiers never deliver more than k_t G i_max = 2.114 N.m on a wheel
    assert np.abs(r["NhwmmGateway.tau_R"]).max() <= 2.114 + 1e-9


def test_vp_case_3_with_start_values(vp_ssp):
    """Another case through parameter_set: case 3's initial pose on the plant and on
    the odometry, 5 s. The end-effector starts on its circle with the desired speed
    0.094 m/s still to reach (a transient of 3.5 mm at 0.1 s, as (21) says), then
    follows it; the look-ahead point starts 0.15 m outside its circle."""
    plant, controller = fmpy_master.parameters(3, "dynamic")
    values = {f"NhwmmPlant.{k}": v for k, v in plant.items()}
    values.update({f"NhwmmController.{k}": controller[k] for k in ("x_c0", "y_c0", "phi0", "case")})
    values.update({"NhwmmController.limit_torque": True})
    r = simulate_ssp(vp_ssp, stop_time=5.0, step_size=fmpy_master.H, parameter_set=parameters(**values))
    t, ee, la = errors(r)
    assert ee.max() < 0.01 and ee[t >= 2].max() < 1e-5, (ee.max(), ee[t >= 2].max())
    assert abs(la[0] - 0.15) < 1e-3 and la[-1] < 0.01, (la[0], la[-1])


@pytest.mark.parametrize("ssp", ["vp_ssp", "hil_ssp"])
def test_the_base_pose_is_recorded(ssp, request):
    """Both systems expose the plant's x_c, y_c, phi as connectors, so simulate_ssp
    records the base (in the HIL system no connection carries it). It starts at the
    case-1 pose, moves, and is the pose the look-ahead point follows from:
    (x_a, y_a) = (x_c, y_c) + L_a (cos phi, sin phi), L_a = 0.1 m, in every row."""
    r = simulate_ssp(request.getfixturevalue(ssp), stop_time=2.0, step_size=1e-3)
    p = "NhwmmPlant."
    x, y, phi = r[p + "x_c"], r[p + "y_c"], r[p + "phi"]
    assert abs(x[0] + 0.10) < 1e-4 and abs(y[0] + 0.05) < 1e-4 and abs(phi[0]) < 1e-3
    assert x[-1] - x[0] > 0.05, (x[0], x[-1])  # case 1 drives forward
    assert np.abs(r[p + "x_a"] - (x + 0.1 * np.cos(phi))).max() < 1e-12
    assert np.abs(r[p + "y_a"] - (y + 0.1 * np.sin(phi))).max() < 1e-12


#: the contact SSPs and `nhwmm.run`'s options for the same system (FMU defaults)
CONTACT_SYSTEMS = [
    ("NhwmmVP-contact.ssp", {"boards": "ideal", "sensing": "encoders"}),
    ("NhwmmHIL-contact.ssp", {"boards": "emulated"}),
]
#: seconds simulated: the start-up, where fmpy's zeros used to start a slip
CONTACT_STOP = 3.0


@pytest.mark.parametrize("archive, options", CONTACT_SYSTEMS)
def test_the_contact_ssps_run_in_fmpy_as_in_nhwmm_run(archive, options):
    """fmpy's defaults, zeros on the first step included, on the contact plant: no
    fault, and the end-effector error after 2 s within 10 times that of nhwmm's own
    master on the same system (`nhwmm.run`, Gauss-Seidel). Before the controller
    rejected the zeros, the first torque (-12 N.m on the right wheel, from a stretched
    arm at the origin) started a slip the loop never recovered from: RMS 3.18 m.
    Measured: NhwmmVP-contact 1.2e-5 m (nhwmm.run 4.7e-5 m), NhwmmHIL-contact 2.2e-4 m
    (2.4e-4 m)."""
    r = simulate_ssp(dist_file(archive), stop_time=CONTACT_STOP, step_size=fmpy_master.H)
    # to the end (fmpy's time is a running sum of h: 3001 rows for 3 s)
    assert r["time"][-1] >= CONTACT_STOP - 1.5 * fmpy_master.H, r["time"][-1]
    assert not r["NhwmmController.fault"].any()
    t, ee, _ = errors(r, "NhwmmContactPlant")
    fmpy_rms = np.sqrt(np.mean(ee[t >= 2] ** 2))
    ours = nhwmm.run(case=1, null_space="dynamic", plant="contact", stop=CONTACT_STOP,
                     dist=str(dist_dir()), **options)
    rust_rms = ours.metrics["tracking"]["ee_rms_after_transient"]
    assert fmpy_rms < 10 * rust_rms, (fmpy_rms, rust_rms)
    # the wheels stay within what the amplifiers and the grip at mu = 2 deliver
    assert np.abs(r["NhwmmContactPlant.tau_R"]).max() < 2.5


def test_the_contact_vp_runs_in_fmpy_with_ideal_sensing():
    """The issue's second failure (fmi2Error under fmpy with pose_source = rate_source
    = 1): the zeros are rejected there too. Measured 1.3e-6 m RMS after 2 s, as
    nhwmm run's 1.3e-6 m."""
    ideal = parameters(**{"NhwmmController.pose_source": 1, "NhwmmController.rate_source": 1})
    r = simulate_ssp(dist_file("NhwmmVP-contact.ssp"), stop_time=CONTACT_STOP,
                     step_size=fmpy_master.H, parameter_set=ideal)
    t, ee, _ = errors(r, "NhwmmContactPlant")
    ours = nhwmm.run(case=1, null_space="dynamic", plant="contact", stop=CONTACT_STOP,
                     sensing="ideal", dist=str(dist_dir()))
    assert np.sqrt(np.mean(ee[t >= 2] ** 2)) < 10 * ours.metrics["tracking"]["ee_rms_after_transient"]
