"""Several instances in one process, and FMU states carried across processes, for
each plant FMU (NhwmmPlant and NhwmmContactPlant)."""

import math
import pathlib
import subprocess
import sys

from fmu_helpers import Run

H = 1e-3
HERE = pathlib.Path(__file__).resolve().parent


def inputs_at(t):
    """A time-varying input, so that every step differs."""
    return [0.3 + 0.1 * math.sin(3 * t), 0.1, 0.05 * math.cos(2 * t), -0.02, 0.1 * math.sin(t), 0.0]


def run_alone(plant, params, steps):
    r = Run(plant, "alone", parameters=params)
    ys = [r.step(k * H, H, inputs_at(k * H)) for k in range(steps)]
    r.close()
    return ys


def test_two_instances_interleaved_equal_each_alone(any_plant):
    plant = any_plant
    pa, pb = {}, {"m_c": 25.0, "L_a": 0.2, "c_w": 0.01}
    steps = 400
    alone_a, alone_b = run_alone(plant, pa, steps), run_alone(plant, pb, steps)
    assert alone_a[-1] != alone_b[-1]  # the parameters matter
    a, b = Run(plant, "a", parameters=pa), Run(plant, "b", parameters=pb)
    for k in range(steps):
        ya = a.step(k * H, H, inputs_at(k * H))
        yb = b.step(k * H, H, inputs_at(k * H))
        assert ya == alone_a[k], k  # bit for bit
        assert yb == alone_b[k], k
    a.close()
    b.close()


def test_state_serialized_here_continues_bit_identically_in_another_process(any_plant, tmp_path):
    plant = any_plant
    r = Run(plant, "original", parameters={"m_c": 19.0, "c_1": 0.02})
    k_save, more = 300, 200
    for k in range(k_save):
        r.step(k * H, H, inputs_at(k * H))
    state = r.s.getFMUstate()
    blob = r.s.serializeFMUstate(state)
    r.s.freeFMUstate(state)
    assert len(blob) > 100
    (tmp_path / "state.bin").write_bytes(blob)
    expected = [
        ",".join(float(x).hex() for x in r.step(k * H, H, inputs_at(k * H)))
        for k in range(k_save, k_save + more)
    ]
    r.close()
    p = subprocess.run(
        [sys.executable, str(HERE / "restore_and_continue.py"), plant.path,
         str(tmp_path / "state.bin"), repr(k_save * H), str(more)],
        capture_output=True, text=True, cwd=HERE,
    )
    assert p.returncode == 0, p.stderr
    got = p.stdout.split()
    assert len(got) == more
    assert got == expected
