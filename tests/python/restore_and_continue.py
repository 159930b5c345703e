"""Helper of test_instances.py, run in a fresh Python process: restores a serialized
FMU state into a new instance of a plant FMU (NhwmmPlant or NhwmmContactPlant)
and continues it.

usage: restore_and_continue.py FMU STATE_FILE T0 STEPS
prints one line per step: the outputs as float.hex, comma separated
"""

import sys
import tempfile

from fmu_helpers import Unzipped, PLANT_INPUTS
from test_instances import inputs_at

fmu, state_file, t0, steps = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
with tempfile.TemporaryDirectory() as d:
    u = Unzipped(fmu, d)
    s = u.slave("restored")
    blob = open(state_file, "rb").read()
    state = s.deSerializeFMUstate(blob)
    s.setFMUstate(state)
    s.freeFMUstate(state)
    ins, outs = u.vrs(PLANT_INPUTS), u.vrs(u.outputs)
    h = 1e-3
    k0 = round(t0 / h)
    for k in range(k0, k0 + steps):
        s.setReal(ins, inputs_at(k * h))
        s.doStep(k * h, h)
        print(",".join(float(x).hex() for x in s.getReal(outs)))
    s.terminate()
    s.freeInstance()
