"""Shared fixtures: where the packaged FMUs and the reference data are.

The tests use the real archives in ``dist/`` (``nhwmm package`` writes them), as an
outside user of the FMUs would; ``NHWMM_DIST`` overrides ``<repo>/dist``. The public
reference trajectory is the repository's own copy (data/reference/README.md).
"""

import os
import pathlib

import pytest

import fmu_helpers

REPO = pathlib.Path(__file__).resolve().parents[2]


def dist_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("NHWMM_DIST", REPO / "dist"))


# the one place Python names it; Rust: nhwmm_robot::REFERENCE_TRAJECTORY
REFERENCE_CSV = REPO / "data" / "reference" / "case_i_const_torque.csv"


@pytest.fixture(scope="session")
def plant_fmu() -> str:
    path = dist_dir() / "NhwmmPlant.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo run --release -p nhwmm-tools -- package` first")
    return str(path)


def dist_file(name: str) -> str:
    path = dist_dir() / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo run --release -p nhwmm-tools -- package` first")
    return str(path)


@pytest.fixture(scope="session")
def controller_fmu() -> str:
    return dist_file("NhwmmController.fmu")


@pytest.fixture(scope="session")
def vp_ssp() -> str:
    return dist_file("NhwmmVP.ssp")


@pytest.fixture(scope="session")
def hil_ssp() -> str:
    return dist_file("NhwmmHIL.ssp")


@pytest.fixture(scope="session")
def nhwmm() -> str:
    """The Rust master's command line (`cargo build --release -p nhwmm-tools`;
    tools/test.sh builds it before pytest); ``NHWMM_BIN`` overrides it."""
    path = pathlib.Path(os.environ.get("NHWMM_BIN", REPO / "target" / "release" / "nhwmm"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo build --release -p nhwmm-tools` first")
    return str(path)


@pytest.fixture(scope="session")
def plant(plant_fmu, tmp_path_factory) -> fmu_helpers.Unzipped:
    """NhwmmPlant.fmu unzipped once for the session."""
    return fmu_helpers.Unzipped(plant_fmu, tmp_path_factory.mktemp("NhwmmPlant"))


@pytest.fixture(scope="session")
def contact_plant(tmp_path_factory) -> fmu_helpers.Unzipped:
    """NhwmmContactPlant.fmu unzipped once for the session."""
    return fmu_helpers.Unzipped(
        dist_file("NhwmmContactPlant.fmu"), tmp_path_factory.mktemp("NhwmmContactPlant")
    )


@pytest.fixture(scope="session", params=["plant", "contact_plant"])
def any_plant(request) -> fmu_helpers.Unzipped:
    """Each plant FMU (NhwmmPlant and NhwmmContactPlant: the same interface)."""
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="session")
def reference_csv() -> pathlib.Path:
    if not REFERENCE_CSV.is_file():
        pytest.fail(f"{REFERENCE_CSV} is missing from the repository")
    return REFERENCE_CSV
