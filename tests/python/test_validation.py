"""Every packaged FMU in dist/ passes the checks outside tools run (NhwmmPlant must
be there; the controller and the gateway are checked as soon as they are packaged)."""

import pathlib
import re
import subprocess
import sys
import zipfile

import fmpy
import pytest
from fmpy.validation import validate_fmu

from conftest import dist_dir

BIN = pathlib.Path(sys.executable).parent
ANSI = re.compile(r"\x1b\[[0-9;]*m")
FMUS = sorted({"NhwmmPlant", *(p.stem for p in dist_dir().glob("*.fmu"))})


@pytest.fixture(params=FMUS)
def any_fmu(request, plant_fmu):
    path = dist_dir() / f"{request.param}.fmu"
    assert path.is_file(), path
    return str(path)


def test_fmpy_validate_fmu_finds_no_problem(any_fmu):
    assert validate_fmu(any_fmu) == []


def test_fmpy_validate_command_exits_0(any_fmu):
    r = subprocess.run([str(BIN / "fmpy"), "validate", any_fmu], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "No problems found" in r.stdout


def test_fmutool_check_reports_no_error(any_fmu):
    r = subprocess.run(
        [str(BIN / "fmutool"), "-input", any_fmu, "-check"], capture_output=True, text=True
    )
    out = ANSI.sub("", r.stdout + r.stderr)
    levels = [line.split("|", 1)[0].strip() for line in out.splitlines() if "|" in line]
    assert r.returncode == 0, out
    assert "ERROR" not in levels and "CRITICAL" not in levels, out
    assert "compliant with FMI-2.0" in out, out
    assert "No semantic error" in out, out


def test_archive_layout_and_documentation(any_fmu):
    md = fmpy.read_model_description(any_fmu)
    identifier = md.coSimulation.modelIdentifier
    assert identifier == pathlib.Path(any_fmu).stem
    with zipfile.ZipFile(any_fmu) as z:
        names = z.namelist()
        assert "modelDescription.xml" in names
        assert f"binaries/linux64/{identifier}.so" in names
        html = z.read("documentation/index.html").decode()
        infos = z.infolist()
    assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in infos)  # reproducible archive
    for v in md.modelVariables:
        assert f"<code>{v.name}</code>" in html, v.name
    for topic in ("<strong>absolute</strong> link angles", "zero-order hold", md.guid):
        assert topic in html, topic
    if identifier == "NhwmmPlant":
        for topic in ("The disturbance pulse", "Runge-Kutta", "1e-9 h"):
            assert topic in html, topic


def test_interface_names_and_units_of_the_spec(plant_fmu):
    md = fmpy.read_model_description(plant_fmu)
    by_name = {v.name: v for v in md.modelVariables}
    inputs = {"tau_R": "N.m", "tau_L": "N.m", "tau_1": "N.m", "tau_2": "N.m", "F_x": "N", "F_y": "N"}
    for name, unit in inputs.items():
        assert by_name[name].causality == "input" and by_name[name].unit == unit
    outputs = [
        "x_c", "y_c", "phi", "theta_R", "theta_L", "theta_1", "theta_2", "dtheta_R", "dtheta_L",
        "dtheta_1", "dtheta_2", "q_1", "q_2", "x_e", "y_e", "x_a", "y_a", "dq_1", "dq_2",
        "kinetic_energy",
    ]
    for name in outputs:
        assert by_name[name].causality == "output", name
        assert by_name[name].unit, name
    for name in ["m_w", "m_c", "L_a", "x_c0", "dtheta_20", "F_dist_x", "t_dist", "T_dist"]:
        assert by_name[name].causality == "parameter", name
