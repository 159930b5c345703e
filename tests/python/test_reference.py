"""The public reference trajectory, reproduced through fmpy's FMU2Slave."""

from fmu_helpers import INITIAL_STATE_PARAMETERS, PLANT_INPUTS, STATES, Run, read_reference

H = 1e-3


def test_reference_trajectory_through_fmpy(plant, reference_csv):
    params, columns, rows = read_reference(reference_csv)
    col = {c: i for i, c in enumerate(columns)}
    assert len(params) == 20 and len(rows) == 3001
    start = dict(params)
    for state, parameter in INITIAL_STATE_PARAMETERS.items():
        start[parameter] = rows[0][col[state]]
    run = Run(plant, parameters=start, stop=rows[-1][col["time"]])
    compared = [c for c in plant.outputs if c in col]
    assert set(STATES) <= set(compared)
    worst = {c: 0.0 for c in compared}
    for k in range(len(rows) - 1):
        t = rows[k][col["time"]]
        assert t == k * H or abs(t - k * H) < 1e-12
        y = run.step(k * H, H, [rows[k][col[n]] for n in PLANT_INPUTS])
        for c, v in zip(plant.outputs, y):
            if c in worst:
                worst[c] = max(worst[c], abs(v - rows[k + 1][col[c]]))
    run.close()
    state_error = max(worst[c] for c in STATES)
    print(f"max abs error over the states: {state_error:.3e}; per column: {worst}")
    assert state_error < 1e-9, worst
    # the derived outputs (x_e, y_e, x_a, y_a, q_1, q_2, kinetic_energy) agree as well
    assert max(worst.values()) < 1e-9, worst
