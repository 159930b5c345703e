"""fmpy.simulate_fmu runs the plant, and it moves as the physics says."""

import numpy as np
import pytest
from fmpy import simulate_fmu

OUT = [
    "x_c", "y_c", "phi", "theta_R", "theta_L", "q_1", "q_2", "dtheta_R", "dtheta_L",
    "x_a", "y_a", "kinetic_energy",
]
L_A = 0.100  # default look-ahead distance


def constant_input(stop, **torques):
    names = ["tau_R", "tau_L", "tau_1", "tau_2", "F_x", "F_y"]
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    values = [torques.get(n, 0.0) for n in names]
    return np.array([(0.0, *values), (stop, *values)], dtype=dtype)


def simulate(plant_fmu, stop, interval, **torques):
    return simulate_fmu(
        plant_fmu,
        stop_time=stop,
        output_interval=interval,
        input=constant_input(stop, **torques),
        output=OUT,
    )


def test_equal_wheel_torques_drive_the_base_forward_along_x(plant_fmu):
    r = simulate(plant_fmu, 1.0, 1e-3, tau_R=0.2, tau_L=0.2)
    assert r["time"][-1] == pytest.approx(1.0)
    dx = r["x_c"][-1] - r["x_c"][0]
    dy = r["y_c"][-1] - r["y_c"][0]
    assert dx > 0.05, dx  # it moves forward, by some centimetres
    assert np.all(np.diff(r["x_c"]) >= 0)  # and never backwards
    # the arm swings and turns the base a little, but the motion stays along +x
    assert abs(dy) < 0.2 * dx, (dx, dy)
    assert abs(r["phi"][-1]) < 0.2
    # both wheels roll forward
    assert r["dtheta_R"][-1] > 0 and r["dtheta_L"][-1] > 0


def test_kinematic_outputs_are_consistent(plant_fmu):
    r = simulate(plant_fmu, 0.5, 1e-3, tau_R=0.3, tau_L=0.1, tau_1=0.05, tau_2=-0.02)
    np.testing.assert_allclose(r["x_a"], r["x_c"] + L_A * np.cos(r["phi"]), atol=1e-12)
    np.testing.assert_allclose(r["y_a"], r["y_c"] + L_A * np.sin(r["phi"]), atol=1e-12)


def test_work_of_constant_torques_equals_kinetic_energy(plant_fmu):
    """No friction, no force: KE(t) = sum of torque x relative joint displacement."""
    tau = dict(tau_R=0.3, tau_L=0.1, tau_1=0.05, tau_2=-0.02)
    r = simulate(plant_fmu, 1.0, 1e-3, **tau)
    work = (
        tau["tau_R"] * (r["theta_R"] - r["theta_R"][0])
        + tau["tau_L"] * (r["theta_L"] - r["theta_L"][0])
        + tau["tau_1"] * (r["q_1"] - r["q_1"][0])
        + tau["tau_2"] * (r["q_2"] - r["q_2"][0])
    )
    assert r["kinetic_energy"][-1] > 0.1
    np.testing.assert_allclose(r["kinetic_energy"], work, rtol=1e-9, atol=1e-12)


def test_10ms_and_1ms_communication_steps_agree_at_1s(plant_fmu):
    tau = dict(tau_R=0.3, tau_L=0.1, tau_1=0.05, tau_2=-0.02)
    fine = simulate(plant_fmu, 1.0, 1e-3, **tau)
    coarse = simulate(plant_fmu, 1.0, 1e-2, **tau)
    assert len(fine) == 1001 and len(coarse) == 101
    for name in OUT:
        assert coarse[name][-1] == pytest.approx(fine[name][-1], abs=1e-9), name
