"""nhwmm.sweep's ``--scheduler`` (docs/robustness.md §1) against a Dask cluster of
separate processes, as a user starts one by hand: ``dask scheduler`` and
``dask worker`` (two worker processes of one thread each) on 127.0.0.1, on ports the
operating system chose (the scheduler writes its address to ``--scheduler-file``).
The sweep's rows equal a LocalCluster's row for row, exactly.

Both clusters are bounded in time (``TIMEOUT`` to come up, ``--death-timeout`` for a
worker left without its scheduler) and their process groups are always ended at the
end, whatever the test did.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import dist_dir
from nhwmm import sweep

from test_sweep import GRID, assert_same_rows, study_file, tasks_of

#: seconds for the scheduler and the workers to come up
TIMEOUT = 60


def start(args, log):
    """A ``dask`` command in a process group of its own (ended by ``stop``)."""
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *args],
        env=os.environ,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )


def stop(proc):
    """SIGTERM to the process group (a worker's nannies and their processes), then
    SIGKILL if it has not ended after 10 s."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
        except ProcessLookupError:
            pass


@pytest.fixture
def scheduler(tmp_path):
    """The address of a ``dask scheduler`` with two ``dask worker`` processes."""
    from distributed import Client

    address_file = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "wb")
    procs = []
    try:
        procs.append(start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                            "--scheduler-file", str(address_file)], log))
        deadline = time.monotonic() + TIMEOUT
        while not address_file.is_file() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp_path / "dask.log").read_text()
            time.sleep(0.1)
        address = json.loads(address_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        procs.append(start(["worker", "--scheduler-file", str(address_file), "--host", "127.0.0.1",
                            "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
                            "--death-timeout", str(TIMEOUT),
                            "--local-directory", str(tmp_path / "workers")], log))
        with Client(address, timeout=TIMEOUT) as c:
            c.wait_for_workers(2, timeout=TIMEOUT)
            assert len(c.scheduler_info()["workers"]) == 2
        yield address
    finally:
        for p in reversed(procs):
            stop(p)
        log.close()


def test_a_sweep_on_separate_scheduler_and_workers_equals_a_local_cluster(tmp_path, scheduler):
    from distributed import Client, LocalCluster

    tasks = tasks_of(study_file(tmp_path, GRID.replace('"grid16"', '"remote"')))
    assert len(tasks) == 16
    remote = sweep.Table(tmp_path / "remote")
    counts = sweep.run_sweep(tasks, remote, dist_dir(), scheduler=scheduler, progress=False, batch=5)
    assert counts == {"total": 16, "skipped": 0, "ran": 16}
    local = sweep.Table(tmp_path / "local")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as lc, \
            Client(lc) as client:
        sweep.run_sweep(tasks, local, dist_dir(), client=client, progress=False, batch=5)
    a, b = remote.read(), local.read()
    assert len(a) == len(b) == 16
    assert (a["error"] == "").all() and not a["diverged"].any()
    # both separate workers ran tasks, and they are not this process
    assert a["worker"].nunique() == 2
    assert all(int(w.split("@")[0]) != os.getpid() for w in a["worker"])
    assert_same_rows(a, b)
