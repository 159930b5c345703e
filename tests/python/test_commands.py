"""The commands of README.md and the docs, run as written, and the Python package's
answers where they used to fail (issue 20).

- Every ``$nhwmm run`` line of README.md's "Case studies" block runs from the checkout
  with ``nhwmm=target/release/nhwmm`` (the block's first line), **shortened**: its
  ``--stop`` replaced or appended with ``--stop 2.5`` (past the 2 s transient, so every
  metric has its window) and ``--out`` a temporary directory; it must exit 0 and write
  what the README says (a CSV and a GIF per variant, one ``metrics*.json``, one figure),
  and no two lines may write the same file. ``--no-output`` must write nothing. The
  lines of the block "To run against boards of your own" run too, on a free port
  instead of 5555 (the machine may run other tests). The README's Python examples run
  as written in a fresh interpreter, the fmpy SSP example shortened to
  ``stop_time=0.5``; ``nhwmm animate`` runs with the options the README shows.
- docs/robustness.md section 1: ``.venv/bin/python -m nhwmm.sweep ... --check`` as
  written; a study file that does not exist exits 2 with a message, no traceback.
- ``nhwmm.run(stop=1e9)`` is refused before it starts, saying what it would need;
  the error is ``nhwmm.NhwmmError`` and survives pickling.

``tools/setup.sh && tools/main.sh`` and ``tools/setup.sh && tools/test.sh`` (README
"Run") are what CI runs; they are not rerun from here.
"""

import os
import pathlib
import pickle
import re
import shlex
import socket
import subprocess
import sys

import pytest

import conftest

import nhwmm

REPO = conftest.REPO
README = (REPO / "README.md").read_text()

SHORT_STOP = "2.5"


def sh_blocks(text: str) -> list[list[str]]:
    """The lines of every ```sh block."""
    return [b.splitlines() for b in re.findall(r"```sh\n(.*?)```", text, re.S)]


def uncommented(line: str) -> str:
    return re.sub(r"\s+#.*$", "", line).strip()


def case_study_block() -> list[str]:
    (block,) = [b for b in sh_blocks(README) if b and b[0].startswith("nhwmm=")]
    return block


def nhwmm_lines() -> list[str]:
    return [uncommented(l) for l in case_study_block() if l.startswith("$nhwmm run")]


def shortened(line: str, out: pathlib.Path) -> str:
    words = shlex.split(line)
    if "--stop" in words:
        words[words.index("--stop") + 1] = SHORT_STOP
    else:
        words += ["--stop", SHORT_STOP]
    return " ".join(shlex.quote(w) if w != "$nhwmm" else w for w in words + ["--out", str(out)])


def run_line(line: str, extra_env: dict | None = None) -> subprocess.CompletedProcess:
    """`line` in bash from the checkout, after the block's definition of $nhwmm."""
    definition = uncommented(case_study_block()[0])
    env = {**os.environ, **(extra_env or {})}
    env.pop("NHWMM_WORKSPACE", None)
    return subprocess.run(
        ["bash", "-c", f"{definition}\n{line}"], cwd=REPO, capture_output=True, text=True, env=env, timeout=900
    )


def written(stdout: str) -> list[pathlib.Path]:
    """The files a run says it wrote (`wrote PATH` or `wrote PATH (...)`)."""
    return [pathlib.Path(m) for m in re.findall(r"^wrote (\S+)", stdout, re.M)]


def test_the_readme_names_its_run_lines():
    lines = nhwmm_lines()
    assert len(lines) >= 8, lines
    assert any("--no-output" in l for l in lines)


@pytest.fixture(scope="module")
def readme_runs(tmp_path_factory):
    """Each README run line, shortened, into one shared directory per case (so that
    two lines writing the same file would show)."""
    base = tmp_path_factory.mktemp("readme")
    runs = {}
    for line in nhwmm_lines():
        case = shlex.split(line)[shlex.split(line).index("--case") + 1]
        out = base / f"case{case}"
        before = set(out.glob("*")) if out.exists() else set()
        r = run_line(shortened(line, out))
        after = set(out.glob("*")) if out.exists() else set()
        runs[line] = (r, out, after - before)
    return runs


@pytest.mark.parametrize("line", nhwmm_lines())
def test_readme_run_line(readme_runs, line):
    r, out, new = readme_runs[line]
    assert r.returncode == 0, f"{line}\n{r.stdout}\n{r.stderr}"
    files = written(r.stdout)
    if "--no-output" in line:
        assert files == [], r.stdout
        assert new == set(), new
        assert "steps in" in r.stdout
        return
    assert set(files) == new, (files, new)
    for f in files:
        assert f.is_file() and f.stat().st_size > 0, f
        assert f.parent == out, f
        assert ":" not in f.name, f
    kinds = [f.suffix for f in files]
    variants = kinds.count(".csv")
    assert variants >= 1 and kinds.count(".gif") == variants, files
    assert [f.name for f in files if f.suffix == ".json"] and all(
        f.name.startswith("metrics") for f in files if f.suffix == ".json"
    ), files
    assert len([f for f in files if f.suffix == ".png" and f.name.startswith("case")]) == 1, files


def test_no_two_readme_lines_write_the_same_file(readme_runs):
    seen = {}
    for line, (r, _, _) in readme_runs.items():
        for f in written(r.stdout):
            assert f not in seen, f"{f}: written by `{seen.get(f)}` and `{line}`"
            seen[f] = line


def test_animate_as_the_readme_shows(readme_runs, tmp_path):
    # `nhwmm animate results/case1/kinematic.csv [-o OUT.gif] [--fps 10] [--speed 1]`
    said = "nhwmm animate results/case1/kinematic.csv [-o OUT.gif] [--fps 10] [--speed 1]"
    assert said in re.sub(r"\s+", " ", README)
    csv = next(f for r, _, _ in readme_runs.values() for f in written(r.stdout) if f.name.startswith("kinematic"))
    gif = tmp_path / "OUT.gif"
    r = run_line(f"$nhwmm animate {csv} -o {gif} --fps 10 --speed 1")
    assert r.returncode == 0, r.stderr
    assert gif.read_bytes()[:6] == b"GIF89a"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_readme_link_lines_against_an_emulator_started_by_hand(tmp_path):
    (block,) = [b for b in sh_blocks(README) if any("--link 127.0.0.1:5555" in l for l in b)]
    emulator_line, run = (uncommented(l) for l in block)
    port = str(free_port())
    emulator_line = emulator_line.replace("5555", port).rstrip("&").strip()
    assert emulator_line.startswith("target/release/nhwmm-board-emulator")
    emu = subprocess.Popen(shlex.split(emulator_line), cwd=REPO, stdout=subprocess.PIPE, text=True)
    try:
        for l in emu.stdout:
            if l.strip() == "ready":
                break
        outs = []
        for i in range(2):
            r = run_line(shortened(run.replace("5555", port), tmp_path / str(i)))
            assert r.returncode == 0, f"{run}\n{r.stdout}\n{r.stderr}"
            outs.append(r.stdout)
        # a second session starts like the first: same initial error
        initial = [re.findall(r"initial ([0-9.]+) m", o) for o in outs]
        assert initial[0] == initial[1] and initial[0], outs
    finally:
        emu.kill()
        emu.wait()


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, re.S)


@pytest.mark.parametrize("index", range(len(python_blocks(README))))
def test_readme_python_example(index):
    code = python_blocks(README)[index]
    # the fmpy example runs the SSPs for 20 s each in fmpy's Python master: shortened
    code = code.replace("stop_time=20.0", "stop_time=0.5")
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, f"{code}\n{r.stderr}"


def test_robustness_check_line_runs_as_written():
    doc = (REPO / "docs" / "robustness.md").read_text()
    (line,) = [uncommented(l) for b in sh_blocks(doc) for l in b if "--check" in l]
    assert line.startswith(".venv/bin/python -m nhwmm.sweep ")
    words = shlex.split(line)
    # the venv of this test run (tools/test.sh: $NHWMM_PYTHON, default .venv/bin/python)
    if not (REPO / words[0]).is_file():
        words[0] = sys.executable
    r = subprocess.run(words, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert re.search(r"montecarlo.toml: \d+ tasks", r.stdout), r.stdout


def test_a_missing_study_file_is_a_message_not_a_traceback(tmp_path):
    missing = tmp_path / "no-such-study.toml"
    r = subprocess.run([sys.executable, "-m", "nhwmm.sweep", str(missing)], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    assert f"{missing}: cannot read the study file" in r.stderr, r.stderr


@pytest.fixture(scope="module")
def dist() -> str:
    conftest.dist_file("NhwmmPlant.fmu")
    conftest.dist_file("NhwmmController.fmu")
    return str(conftest.dist_dir())


def test_a_stop_time_too_long_to_record_is_refused_up_front(dist):
    with pytest.raises(nhwmm.NhwmmError) as e:
        nhwmm.run(case=1, null_space="dynamic", stop=1e9, dist=dist)
    assert "the recording of 1000000000001 rows x 57 columns would need 456 TB of memory" in str(e.value)
    # the interpreter is fine and the pool serves the next run
    assert nhwmm.run(case=1, null_space="dynamic", stop=0.1, dist=dist).signals["time"][-1] == 0.1


def test_the_error_is_nhwmm_NhwmmError_and_pickles(dist):
    assert nhwmm.NhwmmError.__module__ == "nhwmm" and nhwmm.NhwmmError.__name__ == "NhwmmError"
    with pytest.raises(nhwmm.NhwmmError) as e:
        nhwmm.run(case=4, dist=dist)
    err = e.value
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is nhwmm.NhwmmError and str(back) == str(err) == "case 4 is unknown: the paper's cases are 1, 2 and 3"
    assert repr(err).startswith("NhwmmError(")
    r = subprocess.run(
        [sys.executable, "-c", "import nhwmm\ntry:\n    nhwmm.run(case=4)\nexcept nhwmm.NhwmmError as e:\n    raise e"],
        capture_output=True,
        text=True,
    )
    assert "nhwmm.NhwmmError: case 4 is unknown" in r.stderr, r.stderr


def test_a_run_shorter_than_the_transient_has_no_window_after_it(dist):
    m = nhwmm.run(case=1, null_space="dynamic", stop=1.0, dist=dist).metrics
    assert m["tracking"]["ee_rms_after_transient"] is None
    assert m["torques"]["after_transient"] is None
    assert m["tracking"]["ee_initial"] > 0.1


def test_hw_gateway_readme_link_lines_tcp_and_pty(tmp_path):
    """hw-gateway/README.md "Running against your own emulator or boards": the TCP pair
    on a free port instead of 5555, the pty pair on the device the emulator prints
    instead of /dev/pts/N; each run shortened to --stop 2.5 with --out a temporary
    directory."""
    doc = (REPO / "hw-gateway" / "README.md").read_text()
    (block,) = [b for b in sh_blocks(doc) if any("--link /dev/pts/N" in l for l in b)]
    lines = [uncommented(l) for l in block]
    assert len(lines) == 4, lines
    port = str(free_port())
    for k, (emulator_line, run) in enumerate([lines[0:2], lines[2:4]]):
        emulator_line = emulator_line.replace("5555", port).rstrip("&").strip()
        emu = subprocess.Popen(shlex.split(emulator_line), cwd=REPO, stdout=subprocess.PIPE, text=True)
        try:
            device = None
            for l in emu.stdout:
                if l.startswith("pty "):
                    device = l.split()[1]
                if l.strip() == "ready":
                    break
            run = run.replace("5555", port)
            if "/dev/pts/N" in run:
                assert device, "the emulator printed no pty"
                run = run.replace("/dev/pts/N", device)
            words = shlex.split(run) + ["--stop", SHORT_STOP, "--out", str(tmp_path / str(k))]
            r = subprocess.run(words, cwd=REPO, capture_output=True, text=True, timeout=600)
            assert r.returncode == 0, f"{run}\n{r.stdout}\n{r.stderr}"
            assert any(f.suffix == ".csv" for f in written(r.stdout)), r.stdout
        finally:
            emu.kill()
            emu.wait()
