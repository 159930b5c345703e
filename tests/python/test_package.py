"""The Python package `nhwmm` (python/): the Rust master of `nhwmm run` from Python.

- `nhwmm.run` equals `nhwmm run` (the CLI, a fresh process with fresh instances) bit for
  bit on case 1, both null-space laws: every CSV column and the metrics.json entry;
- each .fmu is loaded once per process and its instances are reset and reused: a
  reused instance gives the same numbers as a fresh one;
- runs step with the GIL released: runs on two threads give the serial results, and
  another Python thread runs while a run steps;
- bad input raises nhwmm.NhwmmError with the FMU's message (its own instance's, also
  when runs on two threads fail at once), never a crash.

tools/setup.sh builds and installs the package into .venv (python/README.md).
"""

import csv
import json
import pathlib
import re
import subprocess
import sys
import threading

import numpy as np
import pytest

import conftest

# a missing package fails the run (tools/setup.sh installs it), never skips this file
import nhwmm

CASE1 = ("kinematic", "dynamic")


@pytest.fixture(scope="module")
def dist() -> str:
    conftest.dist_file("NhwmmPlant.fmu")
    conftest.dist_file("NhwmmController.fmu")
    return str(conftest.dist_dir())


@pytest.fixture(scope="module")
def cli(request) -> str:
    """The CLI `nhwmm` (conftest's fixture `nhwmm`; here `nhwmm` is the package)."""
    return request.getfixturevalue("nhwmm")


@pytest.fixture(scope="module")
def cli_case1(cli, dist, tmp_path_factory) -> pathlib.Path:
    """`nhwmm run --case 1` (both laws): its CSVs and metrics.json."""
    out = tmp_path_factory.mktemp("cli-case1")
    subprocess.run(
        [cli, "run", "--case", "1", "--dist", dist, "--out", str(out)],
        cwd=conftest.REPO,
        check=True,
        capture_output=True,
    )
    return out


def read_csv(path: pathlib.Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    header, body = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    return {name: body[:, j] for j, name in enumerate(header)}


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.parametrize("law", CASE1)
def test_run_equals_the_cli_bit_for_bit(cli_case1, dist, law):
    r = nhwmm.run(case=1, null_space=law, dist=dist)
    expected = read_csv(cli_case1 / f"{law}.csv")
    assert r.name == law
    assert list(r.signals) == list(expected)
    assert len(r.signals["time"]) == 20001
    for name, column in expected.items():
        assert r.signals[name].dtype == np.float64
        assert same_bits(r.signals[name], column), name
    metrics = json.loads((cli_case1 / "metrics.json").read_text())
    assert r.metrics == metrics[law]
    assert r["metrics"] is r.metrics and r["signals"] is r.signals


def test_a_2_ms_step_equals_the_cli_step_bit_for_bit(cli, dist, tmp_path):
    """`nhwmm.run(step=0.002)` is `nhwmm run --step 0.002`: every column, bit for bit,
    and the metrics, on the emulated boards (whose sample period it is)."""
    conftest.dist_file("NhwmmGateway.fmu")
    subprocess.run(
        [cli, "run", "--case", "1", "--null-space", "dynamic", "--boards", "emulated",
         "--stop", "1", "--step", "0.002", "--dist", dist, "--out", str(tmp_path)],
        cwd=conftest.REPO, check=True, capture_output=True,
    )
    r = nhwmm.run(case=1, null_space="dynamic", boards="emulated", stop=1.0, step=0.002, dist=dist)
    assert r.name == "dynamic-emulated-step0.002-stop1"
    expected = read_csv(tmp_path / f"{r.name}.csv")
    assert list(r.signals) == list(expected)
    assert len(r.signals["time"]) == 501 and r.signals["time"][-1] == 1.0
    for name, column in expected.items():
        assert same_bits(r.signals[name], column), name
    assert r.metrics == json.loads((tmp_path / f"metrics-{r.name}.json").read_text())[r.name]
    assert r.timing["steps"] == 500 and r.timing["step"] == 0.002
    assert "1 s at 2 ms steps" in r.describe


def test_the_jacobi_master_equals_the_cli_bit_for_bit(cli, dist, tmp_path):
    """`nhwmm.run(master="jacobi")` is `nhwmm run --master jacobi`: every column, bit
    for bit, and the metrics."""
    subprocess.run(
        [cli, "run", "--case", "1", "--null-space", "dynamic", "--master", "jacobi",
         "--stop", "1", "--dist", dist, "--out", str(tmp_path)],
        cwd=conftest.REPO, check=True, capture_output=True,
    )
    r = nhwmm.run(case=1, null_space="dynamic", stop=1.0, master="jacobi", dist=dist)
    assert r.name == "dynamic-jacobi-stop1"
    expected = read_csv(tmp_path / f"{r.name}.csv")
    assert list(r.signals) == list(expected)
    for name, column in expected.items():
        assert same_bits(r.signals[name], column), name
    assert r.metrics == json.loads((tmp_path / f"metrics-{r.name}.json").read_text())[r.name]
    gs = nhwmm.run(case=1, null_space="dynamic", stop=1.0, dist=dist)
    assert not same_bits(gs.signals["NhwmmPlant.x_e"], r.signals["NhwmmPlant.x_e"])


def test_null_space_by_number_and_defaults(dist):
    a = nhwmm.run(case=1, null_space=1, stop=0.5, dist=dist)
    b = nhwmm.run(case=1, null_space="kinematic", stop=0.5, dist=dist)
    assert a.name == "kinematic-stop0.5" and same_bits(a.signals["NhwmmPlant.x_e"], b.signals["NhwmmPlant.x_e"])
    assert a.signals["time"][-1] == 0.5 and len(a.signals["time"]) == 501


def test_a_start_value_changes_the_run_as_the_cli_set_does(cli, dist, tmp_path):
    subprocess.run(
        [cli, "run", "--case", "1", "--null-space", "dynamic", "--stop", "1",
         "--set", "NhwmmPlant.m_c=19.2", "--set", "NhwmmController.Kp_B=10",
         "--dist", dist, "--out", str(tmp_path)],
        cwd=conftest.REPO, check=True, capture_output=True,
    )
    r = nhwmm.run(case=1, null_space="dynamic", stop=1.0, dist=dist,
                  set={"NhwmmPlant.m_c": 19.2, "NhwmmController.Kp_B": 10})
    expected = read_csv(tmp_path / f"{r.name}.csv")
    assert r.name == "dynamic-m_c19.2-Kp_B10-stop1"
    for name, column in expected.items():
        assert same_bits(r.signals[name], column), name
    nominal = nhwmm.run(case=1, null_space="dynamic", stop=1.0, dist=dist)
    assert not np.array_equal(r.signals["NhwmmPlant.x_c"], nominal.signals["NhwmmPlant.x_c"])


def test_the_disturbed_case_returns_its_reference_run(dist):
    r = nhwmm.run(case=2, null_space="dynamic", stop=1.0, dist=dist)
    assert r.reference is not None and r.reference.name == "dynamic-stop1-undisturbed"
    assert "disturbance" in r.metrics and r.reference.metrics is None
    assert len(r.reference.signals["time"]) == len(r.signals["time"])


def test_emulated_boards(dist):
    conftest.dist_file("NhwmmGateway.fmu")
    r = nhwmm.run(case=1, null_space="dynamic", boards="emulated", stop=0.5, dist=dist)
    assert r.name == "dynamic-emulated-stop0.5"
    assert "NhwmmGateway.theta_R_enc" in r.signals


def test_each_fmu_loads_once_and_instances_are_reset_and_reused(dist):
    first = nhwmm.run(case=1, null_space="dynamic", stop=2.0, dist=dist)
    before = nhwmm.counts()
    again = nhwmm.run(case=1, null_space="dynamic", stop=2.0, dist=dist)
    after = nhwmm.counts()
    # nothing unzipped or instantiated: the two instances were reset and reused
    assert after["loads"] == before["loads"]
    assert after["instantiations"] == before["instantiations"]
    assert after["reuses"] == before["reuses"] + 2
    for name, column in first.signals.items():
        assert same_bits(again.signals[name], column), name
    assert again.metrics == first.metrics


def test_a_fresh_process_loads_each_fmu_once(dist):
    """Three runs in a new process: two .fmu files unzipped, two instances made, four
    reuses; the reused runs equal the first."""
    script = f"""
import json, nhwmm, numpy as np
rs = [nhwmm.run(case=1, null_space=law, stop=1.0, dist={dist!r}) for law in ("dynamic", "kinematic", "dynamic")]
same = all(np.array_equal(rs[0].signals[k].view(np.uint64), rs[2].signals[k].view(np.uint64)) for k in rs[0].signals)
print(json.dumps({{"counts": nhwmm.counts(), "same": same}}))
"""
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True)
    got = json.loads(out.stdout)
    assert got["counts"] == {"loads": 2, "instantiations": 2, "reuses": 4}
    assert got["same"]


def test_runs_on_two_threads_equal_the_serial_runs(dist):
    serial = {law: nhwmm.run(case=1, null_space=law, stop=2.0, dist=dist) for law in CASE1}
    results, errors = {}, []

    def work(law):
        try:
            results[law] = nhwmm.run(case=1, null_space=law, stop=2.0, dist=dist)
        except Exception as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(law,)) for law in CASE1]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for law in CASE1:
        for name, column in serial[law].signals.items():
            assert same_bits(results[law].signals[name], column), (law, name)


def test_a_run_releases_the_gil_while_it_steps(dist):
    """With a switch interval of 1000 s no thread is made to give up the GIL: the main
    thread gets it back while the run is still going only if the run released it."""
    started, done = threading.Event(), threading.Event()

    def work():
        started.set()
        nhwmm.run(case=1, null_space="dynamic", dist=dist)
        done.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        t = threading.Thread(target=work)
        t.start()
        started.wait()
        progress = sum(1 for _ in range(1000))  # Python code runs meanwhile
        still_running = not done.is_set()
    finally:
        sys.setswitchinterval(interval)
        t.join()
    assert progress == 1000
    assert still_running, "the main thread ran only after the run had finished"
    assert done.is_set()


def test_concurrent_failures_each_carry_their_own_fmus_message(dist):
    """Two threads fail runs at once on the same FMU (the pool gives each thread its own
    instances; the GIL is released): each error carries the message its own instance
    logged, never the other thread's, and never none."""
    expected = {-5.0: "m_c = -5 lies outside its declared range", float("nan"): "m_c = NaN is not a finite number"}
    rounds = 5000
    barrier = threading.Barrier(len(expected))
    seen = {m: [] for m in expected}

    def work(m_c):
        barrier.wait()
        for _ in range(rounds):
            try:
                nhwmm.run(case=1, stop=0.1, dist=dist, set={"NhwmmPlant.m_c": m_c})
            except nhwmm.NhwmmError as e:
                seen[m_c].append(str(e))

    threads = [threading.Thread(target=work, args=(m,)) for m in expected]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for m_c, text in expected.items():
        assert len(seen[m_c]) == rounds
        wrong = [e for e in seen[m_c] if text not in e]
        assert not wrong, f"{len(wrong)} of {rounds} errors of m_c = {m_c} lack its message, e.g. {wrong[0]!r}"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"set": {"NhwmmPlant.no_such": 1.0}}, "NhwmmPlant has no variable no_such"),
        ({"set": {"NhwmmNothing.m_c": 1.0}}, "NhwmmNothing is not NhwmmController"),
        ({"set": {"NhwmmPlant.m_c": -5.0}}, "m_c = -5 lies outside its declared range [2.2250738585072014e-308, "),
        ({"set": {"NhwmmPlant.m_c": float("nan")}}, "m_c = NaN is not a finite number"),
        ({"set": {"NhwmmController.null_space": 7}}, "null_space = 7 lies outside its declared range [1, 2]"),
        ({"set": {"NhwmmPlant.m_c": [1, 2]}}, "expected a float"),
        ({"case": 4}, "case 4 is unknown"),
        ({"null_space": "geometric"}, "expected \"kinematic\" (1) or \"dynamic\" (2)"),
        ({"null_space": 3}, "expected \"kinematic\" (1) or \"dynamic\" (2)"),
        ({"boards": "wired"}, "boards=\"wired\""),
        ({"boards": "link"}, "nhwmm run --boards link"),
        ({"sensing": "ideal", "boards": "emulated"}, "--sensing ideal needs --boards ideal"),
        ({"stop": -1.0}, "must be positive"),
        ({"stop": 0.0105}, "not a whole number of steps"),
        ({"step": 0.0}, "the step 0 s must be a positive number of seconds"),
        ({"step": 0.003}, "the step 0.003 s does not divide the stop time 0.1 s"),
        ({"step": 0.5}, "longer than 0.1 s"),
        ({"plant": "mujoco"}, "plant=\"mujoco\": expected \"ideal\" or \"contact\""),
        ({"master": "parallel"}, "master=\"parallel\": expected \"gauss-seidel\" or \"jacobi\""),
        ({"plant": "contact", "set": {"NhwmmPlant.mu": 1.0}}, "this run's plant is NhwmmContactPlant"),
    ],
)
def test_bad_input_raises_with_the_reason(dist, kwargs, message):
    args = {"case": 1, "null_space": "dynamic", "stop": 0.1, "dist": dist, **kwargs}
    with pytest.raises(nhwmm.NhwmmError) as e:
        nhwmm.run(**args)
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)
    # the process is fine and the pool still serves runs
    assert nhwmm.run(case=1, null_space="dynamic", stop=0.1, dist=dist).signals["time"][-1] == 0.1


def test_the_contact_plant_runs_under_its_own_name(dist):
    r = nhwmm.run(case=1, null_space="dynamic", stop=0.1, dist=dist, plant="contact",
                  set={"NhwmmContactPlant.mu": 1.5})
    assert r.signals["time"][-1] == 0.1
    assert "NhwmmContactPlant.slipping" in r.signals
    assert not any(c.startswith("NhwmmPlant.") for c in r.signals)


def test_a_refused_value_names_the_fmu_and_its_call(dist):
    with pytest.raises(nhwmm.NhwmmError) as e:
        nhwmm.run(case=1, stop=0.1, dist=dist, set={"NhwmmPlant.m_c": -5.0})
    assert re.match(r"NhwmmPlant#\d+: fmi2SetReal\(", str(e.value)), str(e.value)


def test_a_missing_dist_is_named(tmp_path):
    with pytest.raises(nhwmm.NhwmmError, match="does not exist: run `nhwmm package` first"):
        nhwmm.run(case=1, stop=0.1, dist=tmp_path)


def test_variables_lists_names_causality_and_bounds(dist):
    vs = {v["name"]: v for v in nhwmm.variables("NhwmmPlant", dist=dist)}
    m_c = vs["m_c"]
    assert m_c["type"] == "Real" and m_c["causality"] == "parameter"
    assert float(m_c["start"]) > 0 and m_c["unit"] == "kg"
    assert vs["x_c"]["causality"] == "output"
    assert vs["tau_R"]["causality"] == "input"
    by_path = nhwmm.variables(pathlib.Path(dist) / "NhwmmController.fmu")
    ns = next(v for v in by_path if v["name"] == "null_space")
    assert ns["type"] == "Integer" and ns["min"] == "1" and ns["max"] == "2"
