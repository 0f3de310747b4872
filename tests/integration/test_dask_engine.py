"""Episodes on Dask distributed (issue 15): the same rows whatever the number of workers, no row lost when a
worker is killed mid-run, and a scheduler and its worker on two "hosts" (network namespaces) running
``evaluate --scheduler``."""
import csv
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from iapf_bringup.evaluation.engine import cluster_engine, dask_engine, finished_outputs, in_this_process
from iapf_bringup.evaluation.harness import Episode, run_episode, run_episodes

pytestmark = pytest.mark.integration

TIMING_COLUMNS = {"compute_ms_mean", "compute_ms_max", "guidance_pct", "guidance_ms_max"}
EPISODES = [Episode("corridor_empty_0", planner, seed=seed, timeout_s=6.0)
            for planner in ("iapf", "apf", "dwa") for seed in (1, 2)]


def comparable(row):
    """A row without its wall-time columns, NaN as None (NaN != NaN)."""
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()
            if k not in TIMING_COLUMNS}


@pytest.fixture(scope="module")
def serial_rows():
    return [comparable(output.row) for output in run_episodes(EPISODES, in_this_process)]


@pytest.mark.parametrize("workers", [1, 2])
def test_the_same_seeds_give_the_same_rows_whatever_the_number_of_workers(serial_rows, workers):
    with cluster_engine(workers) as engine:
        rows = [comparable(output.row) for output in run_episodes(EPISODES, engine)]
    assert rows == serial_rows


def test_a_worker_killed_mid_run_loses_no_row(serial_rows):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with Client(cluster) as client:
            client.wait_for_workers(2)
            engine = dask_engine(cluster.scheduler_address)
            rows, killed = [None] * len(EPISODES), None
            for index, output in finished_outputs(run_episode, EPISODES, engine):
                rows[index] = comparable(output.row)
                if killed is None:  # kill a worker that is running an episode now
                    deadline = time.monotonic() + 30.0
                    while not (busy := [w for w, keys in client.processing().items() if keys]):
                        assert time.monotonic() < deadline, "no worker busy after the first row"
                        time.sleep(0.01)
                    killed = client.run(os.getpid, workers=busy[:1])[busy[0]]
                    os.kill(killed, signal.SIGKILL)
            assert killed is not None
            alive = client.run(os.getpid).values()
    assert killed not in alive
    assert rows == serial_rows


def test_a_scheduler_and_a_worker_on_two_hosts_run_evaluate(tmp_path, hosts):
    address = f"tcp://{hosts.sensor_address}:8786"
    scheduler = subprocess.Popen([*hosts.exec_prefix(hosts.sensor), sys.executable, "-m", "distributed.cli.dask_scheduler",
                                  "--host", hosts.sensor_address, "--port", "8786", "--no-dashboard"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    worker = subprocess.Popen([*hosts.exec_prefix(hosts.robot), sys.executable, "-m", "distributed.cli.dask_worker",
                               address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                               "--name", "robot_host_worker"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    arguments = ["--scenarios", "collision_5_1", "--algorithms", "iapf", "dwa", "--no-progress"]
    try:
        remote = subprocess.run([*hosts.exec_prefix(hosts.sensor), sys.executable, "-m",
                                 "iapf_bringup.evaluation.evaluate", *arguments, "--scheduler", address,
                                 "--out", str(tmp_path / "remote")], capture_output=True, text=True, timeout=300)
    finally:
        for process in (worker, scheduler):
            os.killpg(process.pid, signal.SIGTERM)
        worker_log = worker.communicate(timeout=30)[1]
        scheduler.communicate(timeout=30)
    assert remote.returncode == 0, remote.stderr[-3000:]
    assert "robot_host_worker" in worker_log or "Registered to" in worker_log, worker_log[-2000:]
    local = subprocess.run([sys.executable, "-m", "iapf_bringup.evaluation.evaluate", *arguments,
                            "--out", str(tmp_path / "local")], capture_output=True, text=True, timeout=300)
    assert local.returncode == 0, local.stderr[-3000:]
    rows = {}
    for name in ("remote", "local"):
        with open(tmp_path / name / "results.csv") as table:
            rows[name] = [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(table)]
    assert len(rows["local"]) == 2 and rows["remote"] == rows["local"]


def test_an_unreachable_scheduler_is_one_line_and_exit_code_2(tmp_path, capsys):
    from iapf_bringup.evaluation import evaluate

    code = evaluate.main(["--scenarios", "collision_5_1", "--algorithms", "iapf", "--no-progress",
                          "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no Dask scheduler answers there" in err[0], err
