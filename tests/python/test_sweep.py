"""nhwmm.sweep (docs/robustness.md §1): study files refused before any task runs,
Dask runs equal to serial ones row for row, a killed worker and an interrupted
sweep losing and duplicating no row.

The runs are case 1 cut short (``stop`` below), on the packaged ``dist/*.fmu``
through ``nhwmm.run``, with the package installed (tools/python-package.sh, as
tools/test.sh does before pytest): the Dask workers are processes of their own and
import it as any user's would.
"""

import math
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from conftest import REPO, dist_dir
from nhwmm import sweep

#: short runs: the test is about the orchestration, not the physics
STOP = 1.0


def study_file(tmp_path: pathlib.Path, body: str, name: str = "t") -> pathlib.Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(textwrap.dedent(body).lstrip())
    return p


GRID = f"""
    name = "grid16"
    case = 1
    stop = {STOP}
    null_space = ["kinematic", "dynamic"]

    [[grid]]
    label = "mass"
    "NhwmmPlant.m_c" = {{ relative = true, values = [-0.3, -0.1, 0.1, 0.3] }}
    "NhwmmController.Kp_B" = [2.0, 8.0]
    """


def tasks_of(path) -> list:
    return sweep.expand(sweep.load_study(path), sweep.read_variables(dist_dir()))


def comparable(df):
    df = df.drop(columns=[c for c in sweep.TIMING_COLUMNS if c in df.columns])
    return df.sort_values("id").reset_index(drop=True)[sorted(df.columns)]


def assert_same_rows(a, b):
    a, b = comparable(a), comparable(b)
    assert list(a.columns) == list(b.columns)
    assert list(a["id"]) == list(b["id"])
    for c in a.columns:
        for x, y in zip(a[c], b[c]):
            if isinstance(x, float) and math.isnan(x):
                assert isinstance(y, float) and math.isnan(y), c
            else:
                assert x == y, f"{c}: {x!r} != {y!r}"  # exact: same floats


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(c)
    yield client
    client.close()
    c.close()


@pytest.mark.parametrize(
    "body, line, words",
    [
        (
            """
            name = "bad"
            stop = 1.0

            [[grid]]
            label = "x"
            "NhwmmPlant.m_c" = { relative = true, values = [0.0, 0.1] }
            "NhwmmPlant.m_cc" = [1.0, 2.0]
            """,
            7,
            "no such variable",
        ),
        (
            """
            name = "bad"
            [set]
            "NhwmmController.Kp" = 100.0

            [[monte_carlo]]
            samples = 10
            seed = 1
            "NhwmmPlant.m_c" = { relative = true, uniform = [-1.5, 0.3] }
            """,
            8,
            "below the minimum 2.22507e-308",
        ),
        (
            """
            name = "bad"
            boards = "emulated"
            [set]
            "NhwmmGateway.pwm_bits" = 17

            [[grid]]
            "NhwmmController.Kp" = [100.0]
            """,
            4,
            "above the maximum 16",
        ),
        (
            """
            name = "bad"
            [[grid]]
            "NhwmmPlant.x_e" = [1.0]
            """,
            3,
            "is an output",
        ),
        (
            """
            name = "bad"
            [[grid]]
            "NhwmmController.null_space" = [1.5]
            """,
            3,
            "is an Integer",
        ),
        (
            """
            name = "bad"
            stop = 1.0
            step = 0
            [[grid]]
            "NhwmmController.Kp" = [100.0]
            """,
            3,
            "step = 0: the step 0 s must be a positive number of seconds",
        ),
        (
            """
            name = "bad"
            stop = 1.0
            [[grid]]
            label = "step"
            step = [0.001, 0.003]
            """,
            5,
            "step = 0.003: the step 0.003 s does not divide the stop time 1 s",
        ),
        (
            """
            name = "bad"
            [[grid]]
            stop = 2.0
            step = [0.001, 0.2]
            """,
            4,
            "longer than 0.1 s",
        ),
        (
            """
            name = "bad"
            plant = "soft"
            [[grid]]
            "NhwmmController.Kp" = [100.0]
            """,
            2,
            "plant 'soft' is not one of ('ideal', 'contact')",
        ),
        (
            """
            name = "bad"
            plant = "contact"
            [[grid]]
            "NhwmmPlant.m_c" = [17.0]
            """,
            4,
            'NhwmmPlant is the plant of plant = "ideal"; this study runs plant = "contact"',
        ),
        (
            """
            name = "bad"
            [[grid]]
            "NhwmmContactPlant.mu" = [0.5]
            """,
            3,
            "'NhwmmContactPlant' is not one of NhwmmPlant, NhwmmController, NhwmmGateway",
        ),
    ],
)
def test_a_bad_study_is_refused_before_any_task_naming_the_line(tmp_path, body, line, words):
    path = study_file(tmp_path, body)
    out = tmp_path / "table"
    ran = []
    with pytest.raises(sweep.StudyError) as e:
        tasks = tasks_of(path)
        sweep.run_serial(tasks, sweep.Table(out), dist_dir(), runner=lambda t, d: ran.append(t))
    msg = str(e.value)
    assert msg.startswith(f"{path}:{line}: "), msg
    assert words in msg, msg
    assert ran == [] and not out.exists()
    # the command says the same and exits 2, writing nothing
    p = subprocess.run(
        [sys.executable, "-m", "nhwmm.sweep", str(path), "--serial", "--out", str(out), "--dist", str(dist_dir())],
        capture_output=True,
        text=True,
        env=os.environ,
    )
    assert p.returncode == 2, p.stderr
    assert f"{path}:{line}: " in p.stderr and words in p.stderr
    assert not out.exists()


def test_expansion_is_reproducible_and_ids_are_stable(tmp_path):
    mc = study_file(
        tmp_path,
        """
        name = "mc"
        stop = 1.0
        [[monte_carlo]]
        samples = 5
        seed = 7
        "NhwmmPlant.m_c" = { relative = true, uniform = [-0.3, 0.3] }
        "NhwmmPlant.c_w" = { uniform = [0.0, 0.1] }
        """,
    )
    a, b = tasks_of(mc), tasks_of(mc)
    assert len(a) == 10  # 5 samples x 2 laws
    assert [t.id for t in a] == [t.id for t in b] and len({t.id for t in a}) == 10
    assert [t.set for t in a] == [t.set for t in b]
    # both laws run the same plants
    assert a[0].set == a[1].set and a[0].null_space != a[1].null_space
    assert all(0.7 * 17.25 <= t.set["NhwmmPlant.m_c"] <= 1.3 * 17.25 for t in a)


def test_a_step_axis_gives_tasks_at_their_steps(tmp_path):
    path = study_file(
        tmp_path,
        """
        name = "steps"
        stop = 20.0
        boards = "emulated"
        null_space = "dynamic"
        [[grid]]
        label = "step"
        stop = 0.21
        step = [0.001, 0.003, 0.007]
        """,
    )
    tasks = tasks_of(path)
    assert [t.step for t in tasks] == [0.001, 0.003, 0.007]
    assert all(t.stop == 0.21 and t.set == {} for t in tasks)
    # the default step is no input: the ids of the studies without a step stay
    assert "step" not in tasks_of(study_file(tmp_path, GRID))[0].inputs()
    assert tasks[0].inputs()["step"] == 0.001
    row = sweep.run_task(tasks[1], str(dist_dir()))
    assert row["error"] == "" and not row["diverged"], row["error"]
    assert row["step"] == 0.003 and row["stop"] == 0.21


@pytest.mark.parametrize("study", sorted(p.name for p in (REPO / "data" / "studies").glob("*.toml")))
def test_every_shipped_study_expands_against_the_packaged_fmus(study):
    tasks = tasks_of(REPO / "data" / "studies" / study)
    assert tasks and len({t.id for t in tasks}) == len(tasks)


def test_a_contact_study_runs_on_the_contact_plant(tmp_path):
    path = study_file(
        tmp_path,
        """
        name = "contact"
        plant = "contact"
        stop = 0.2
        null_space = "dynamic"
        [[grid]]
        label = "mu"
        "NhwmmContactPlant.mu" = [0.5, 2.0]
        """,
    )
    tasks = tasks_of(path)
    assert [t.set for t in tasks] == [{"NhwmmContactPlant.mu": 0.5}, {"NhwmmContactPlant.mu": 2.0}]
    assert all(t.inputs()["plant"] == "contact" for t in tasks)
    # the plant is an input of the id; the ideal plant's ids stay as they were
    assert "plant" not in tasks_of(study_file(tmp_path, GRID))[0].inputs()
    row = sweep.run_task(tasks[1], str(dist_dir()))
    assert row["error"] == "" and not row["diverged"], row["error"]
    assert row["plant"] == "contact" and row["NhwmmContactPlant.mu"] == 2.0
    # the end-effector error at the stop time comes from the contact plant's signals
    assert math.isfinite(row["run.ee_final"]) and row["run.ee_final"] < 0.2


def test_dask_sweep_equals_serial_row_for_row(tmp_path, cluster):
    tasks = tasks_of(study_file(tmp_path, GRID))
    assert len(tasks) == 16
    serial = sweep.Table(tmp_path / "serial")
    sweep.run_serial(tasks, serial, dist_dir())
    dask = sweep.Table(tmp_path / "dask")
    counts = sweep.run_sweep(tasks, dask, dist_dir(), client=cluster, progress=False, batch=5)
    assert counts == {"total": 16, "skipped": 0, "ran": 16}
    a, b = serial.read(), dask.read()
    assert len(a) == len(b) == 16
    assert len(dask.parts()) >= 4  # written as they came, in batches of 5
    assert (a["error"] == "").all() and not a["diverged"].any()
    assert b["worker"].nunique() == 2  # both workers ran tasks
    assert_same_rows(a, b)


def test_a_worker_killed_mid_sweep_loses_and_duplicates_no_row(tmp_path, cluster):
    tasks = tasks_of(study_file(tmp_path, GRID.replace('"grid16"', '"kill"').replace("[2.0, 8.0]", "[2.0, 4.0, 8.0]")))
    assert len(tasks) == 24
    pids = list(cluster.run(os.getpid).values())
    killed = []

    def on_row(row):
        if len(killed) == 0 and int(row["worker"].split("@")[0]) in pids:
            victim = next(p for p in pids if p != int(row["worker"].split("@")[0]))
            os.kill(victim, signal.SIGTERM)
            killed.append(victim)

    table = sweep.Table(tmp_path / "t")
    counts = sweep.run_sweep(tasks, table, dist_dir(), client=cluster, progress=False, on_row=on_row, batch=4)
    assert killed, "no worker was killed"
    df = table.read()
    assert counts["ran"] == 24
    assert sorted(df["id"]) == sorted(t.id for t in tasks)  # none lost, none twice
    assert not df["diverged"].any()


def test_an_interrupted_sweep_runs_only_the_missing_tasks(tmp_path):
    path = study_file(tmp_path, GRID.replace('"grid16"', '"resume"').replace("[2.0, 8.0]", "[2.0, 4.0, 8.0, 16.0]"))
    tasks = tasks_of(path)
    assert len(tasks) == 32
    out = tmp_path / "t"
    table = sweep.Table(out)
    # a sweep killed (SIGKILL, client and its workers) once its first parts are on disk
    proc = subprocess.Popen(
        [sys.executable, "-m", "nhwmm.sweep", str(path), "--workers", "1", "--batch", "3", "--out", str(out), "--dist", str(dist_dir()), "--no-progress"],
        env=os.environ,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while len(table.parts()) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    before = table.ids()
    assert 0 < len(before) < 32, len(before)
    assert len(table.read()) == len(before)  # no partial or duplicate part
    counts = sweep.run_sweep(tasks, table, dist_dir(), workers=1, progress=False)
    assert counts == {"total": 32, "skipped": len(before), "ran": 32 - len(before)}
    df = table.read()
    assert sorted(df["id"]) == sorted(t.id for t in tasks)
    # and once complete, a rerun runs nothing
    assert sweep.run_sweep(tasks, table, dist_dir(), workers=1, progress=False)["ran"] == 0
