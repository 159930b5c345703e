"""What an outside user sees when something is wrong: refusals, with reasons in the log."""

import math

import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import Log, Run

H = 1e-3


def test_instantiate_with_a_wrong_guid_fails_and_says_why(plant):
    log = Log()
    with pytest.raises(Exception, match="Failed to instantiate"):
        plant.slave("wrong", guid="{00000000-0000-0000-0000-000000000000}", log=log)
    assert "GUID" in log.text(), log.text()


def test_setting_nan_is_refused_and_changes_nothing(plant):
    log = Log()
    r = Run(plant, log=log)
    tau_r = plant.vr["tau_R"]
    r.s.setReal([tau_r], [0.25])
    with pytest.raises(FMICallException):
        r.s.setReal([tau_r], [math.nan])
    assert r.s.getReal([tau_r]) == [0.25]
    assert any(s == 3 and "tau_R = NaN" in m for s, _, m in log.messages), log.text()
    r.s.doStep(0.0, H)  # the instance is still usable
    r.close()


def test_setting_a_fixed_parameter_after_initialization_fails(plant):
    log = Log()
    r = Run(plant, log=log)
    m_c = plant.vr["m_c"]
    with pytest.raises(FMICallException):
        r.s.setReal([m_c], [20.0])
    assert r.s.getReal([m_c]) == [17.25]
    assert "m_c is a fixed parameter" in log.text(), log.text()
    r.s.doStep(0.0, H)
    r.close()


def test_look_ahead_on_the_axle_fails_initialization_with_singular_in_the_log(plant):
    log = Log()
    s = plant.slave("singular", log=log)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([plant.vr["L_a"]], [-0.116])  # == -d
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert any(status == 3 and "singular" in message for status, _, message in log.messages), log.text()
    s.freeInstance()


def test_do_step_not_continuing_from_the_last_point_is_refused(plant):
    log = Log()
    r = Run(plant, log=log)
    r.s.doStep(0.0, H)
    with pytest.raises(FMICallException):
        r.s.doStep(0.5, H)
    assert "does not continue" in log.text(), log.text()
    r.s.doStep(H, H)  # refused calls keep the state: the right time still works
    r.close()
