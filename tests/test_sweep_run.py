"""ddwmr sweep with the real engine and real processes: a serial run is the reference; a
LocalCluster of 2 worker processes and a `dask scheduler` with 2 `dask worker` processes (driven
through the CLI's --scheduler) must store bit-identical tables; a worker killed mid-study, a
crashed and an interrupted study still store every run exactly once; a failing case is a row.

The studies are small (runs of 0.3-2.5 s at 10 kHz) so that the file takes well under a minute.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import ddwmr._ddwmr as compiled
import distributed  # noqa: F401
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from ddwmr import sweep
from ddwmr.sweep.store import EXECUTION_COLUMNS
from distributed import Client, LocalCluster

TIMEOUT = 120  # s, for every subprocess and wait below


def write_study(tmp_path: Path, seconds: float = 0.3, extra: str = "", kp: int = 3) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(f"""
name = "t"
seed = 11
metrics_from = 0.1
samples = 2
[base]
builtin = ["nominal", "load-steps"]
[base.scenario]
seconds = {seconds}
rate_hz = 10000
[[axes]]
path = "gains.switched.Kp"
logspace = [1.0, 45.0, {kp}]
[[axes]]
path = "truth.buck_r.L"
distribution = {{ kind = "uniform", low = 0.8, high = 1.2, relative = true }}
{extra}
""")
    return path


def results(out: Path) -> pa.Table:
    return sweep.read_runs(out).drop_columns(list(EXECUTION_COLUMNS))


def raw_ids(out: Path) -> list[str]:
    return [i for p in sorted((out / "runs").glob("part-*.parquet"))
            for i in pq.read_table(p, columns=["run_id"]).column("run_id").to_pylist()]


def env() -> dict[str, str]:
    package_parent = Path(compiled.__file__).resolve().parents[1]
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join(filter(None, [str(package_parent), e.get("PYTHONPATH")]))
    return e


def cli(*args: str, **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ddwmr.cli", "sweep", *args, "--no-progress"], env=env(),
                          capture_output=True, text=True, timeout=TIMEOUT, check=False, **kw)  # type: ignore[call-overload]


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pa.Table]:
    tmp = tmp_path_factory.mktemp("serial")
    study = sweep.load(write_study(tmp))
    summary = sweep.run_study(study, tmp / "out", serial=True, progress=False)
    # 2 bases x 3 Kp x 2 samples: 12 switched runs; the average does not read Kp: 4 runs.
    assert (summary.total, summary.ran, summary.errors) == (16, 16, 0)
    return tmp / "study.toml", results(tmp / "out")


def test_serial_results_are_complete_and_cases_join_both_controllers(reference: tuple[Path, pa.Table],
                                                                     tmp_path: Path) -> None:
    study_path, table = reference
    assert table.num_rows == 16 and set(table.column("status").to_pylist()) == {"ok"}
    out = study_path.parent / "out"
    cases = sweep.read_cases(out)
    assert cases.num_rows == 12
    avg = cases.column("average.pos_err_max").to_pylist()
    sw = cases.column("switched.pos_err_max").to_pylist()
    assert all(v is not None and v > 0 for v in avg + sw)
    # The average's run is shared by the 3 K_p of a (base, sample) and stored once.
    assert len(set(cases.column("average.run_id").to_pylist())) == 4
    # The stored value of a case is what a plain run of that scenario gives.
    from ddwmr import experiment as ex
    from ddwmr import scenario_file as sf
    row = cases.slice(5, 1).to_pylist()[0]
    doc = {**sweep.load(study_path).bases[1 if row["base"] == "load-steps" else 0].doc}
    doc.update(controller="switched", gains={"switched": {"Kp": row["gains.switched.Kp"]}},
               truth={"buck_r": {"L": row["truth.buck_r.L"]}})
    built = sf.build(sf.parse(doc, "x"))
    built = dataclasses.replace(built, options={**built.options, "metrics_from": 0.1})
    assert ex.outcome_of(built, "switched").metrics["pos_err_max"] == row["switched.pos_err_max"]


def test_local_cluster_of_two_processes_is_bit_identical(reference: tuple[Path, pa.Table], tmp_path: Path) -> None:
    study_path, expected = reference
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        summary = sweep.run_study(sweep.load(study_path), tmp_path / "out", client=client, progress=False)
    assert summary.workers == 2 and summary.ran == 16
    got = results(tmp_path / "out")
    assert got.equals(expected)
    workers = set(sweep.read_runs(tmp_path / "out").column("worker").to_pylist())
    assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)


def test_cli_default_local_cluster(reference: tuple[Path, pa.Table], tmp_path: Path) -> None:
    study_path, expected = reference
    done = cli(str(study_path), "--out", str(tmp_path / "out"), "--workers", "2")
    assert done.returncode == 0, done.stderr
    assert "16 runs" in done.stderr and "0 failed" in done.stderr
    assert results(tmp_path / "out").equals(expected)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## Distributions" in report and "## Worst cases by pos_err_max" in report
    assert (tmp_path / "out" / "figures" / "ecdf-pos_err_max.png").stat().st_size > 1000
    # Same command again: everything is stored, nothing runs.
    again = cli(str(study_path), "--out", str(tmp_path / "out"), "--workers", "2", "--no-report")
    assert again.returncode == 0 and "0 runs" in again.stderr and "16 stored before" in again.stderr


def _start(args: list[str], log: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "dask", *args], env=env(), stdout=subprocess.DEVNULL,
                            stderr=open(log, "wb"), start_new_session=True)


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def test_scheduler_and_two_dask_workers_through_the_cli(reference: tuple[Path, pa.Table], tmp_path: Path) -> None:
    study_path, expected = reference
    info = tmp_path / "scheduler.json"
    procs = [_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(info)], tmp_path / "scheduler.log")]
    try:
        deadline = time.monotonic() + TIMEOUT
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(_start(["worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                                 "--name", f"w{i}"], tmp_path / f"worker{i}.log"))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=TIMEOUT)
        done = cli(str(study_path), "--out", str(tmp_path / "out"), "--scheduler", address, "--no-report")
        assert done.returncode == 0, done.stderr
        assert results(tmp_path / "out").equals(expected)
        assert len(set(sweep.read_runs(tmp_path / "out").column("worker").to_pylist())) == 2
    finally:
        _stop(procs)


def test_killed_worker_is_rescheduled_and_every_run_stored_once(tmp_path: Path) -> None:
    # Longer runs, so that the study is still going when a worker dies.
    study = sweep.load(write_study(tmp_path, seconds=2.5, kp=6))
    serial = tmp_path / "serial"
    sweep.run_study(study, serial, serial=True, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        killed: list[int] = []

        def kill_one(_: int) -> None:
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        summary = sweep.run_study(study, tmp_path / "out", client=client, progress=False, on_rows=kill_one)
    assert killed and summary.lost == 0 and summary.errors == 0
    ids = raw_ids(tmp_path / "out")
    assert len(ids) == len(set(ids)) == summary.total == 28
    assert results(tmp_path / "out").equals(results(serial))


def test_crash_then_resume_stores_every_run_exactly_once(tmp_path: Path) -> None:
    path = write_study(tmp_path, seconds=2.5, kp=6)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ddwmr.cli", "sweep", str(path), "--out", str(out), "--serial",
                             "--no-progress", "--no-report"], env=env(), stderr=subprocess.PIPE)
    journal = out / "journal.jsonl"
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 5:
            break
        time.sleep(0.02)
    proc.kill()  # a crash: no clean-up of any kind
    proc.wait()
    stored = journal.read_text().count("\n")
    assert 5 <= stored < 28, "the study finished before it could be interrupted"
    done = cli(str(path), "--out", str(out), "--serial", "--no-report")
    assert done.returncode == 0, done.stderr
    assert f"{28 - stored} runs" in done.stderr or "stored before" in done.stderr
    ids = raw_ids(out)
    assert len(ids) == len(set(ids)) == 28
    reference = tmp_path / "ref"
    sweep.run_study(sweep.load(path), reference, serial=True, progress=False)
    assert results(out).equals(results(reference))


def test_interrupt_then_resume_and_a_changed_study_is_refused(tmp_path: Path) -> None:
    path = write_study(tmp_path)
    study = sweep.load(path)
    out = tmp_path / "out"
    count = [0]

    def ctrl_c(n: int) -> None:
        count[0] += n
        if count[0] >= 6:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run_study(study, out, serial=True, progress=False, on_rows=ctrl_c)
    assert len(raw_ids(out)) == 6  # everything completed before Ctrl-C is in Parquet
    summary = sweep.run_study(study, out, serial=True, progress=False)
    assert (summary.stored_before, summary.ran) == (6, 10)
    ids = raw_ids(out)
    assert len(ids) == len(set(ids)) == 16
    # A changed study file is refused, and accepted with --restart.
    path.write_text(path.read_text().replace("seed = 11", "seed = 12"))
    refused = cli(str(path), "--out", str(out), "--serial")
    assert refused.returncode == 2 and "different study" in refused.stderr and "--restart" in refused.stderr
    restarted = cli(str(path), "--out", str(out), "--serial", "--restart", "--no-report")
    assert restarted.returncode == 0 and "16 runs" in restarted.stderr


def test_failing_case_is_a_row_with_its_error(tmp_path: Path) -> None:
    # k_e = 2 makes the paper's K = 0.634 need a negative friction (K > 1/k_e): a combination the
    # schema accepts and the simulator rejects. The other case runs.
    path = tmp_path / "bad.toml"
    path.write_text("""
controllers = ["average"]
metrics_from = 0.1
[base]
builtin = "nominal"
scenario = { seconds = 0.3, rate_hz = 10000 }
[[axes]]
path = "params.motor_r.ke"
values = [1.2, 2.0]
""")
    out = tmp_path / "out"
    done = cli(str(path), "--out", str(out), "--workers", "2")
    assert done.returncode == 0, done.stderr
    assert "1 failed" in done.stderr
    rows = {r["params.motor_r.ke"]: r for r in sweep.read_runs(out).to_pylist()}
    assert rows[1.2]["status"] == "ok" and rows[1.2]["error"] is None
    bad = rows[2.0]
    assert bad["status"] == "error" and bad["error_key"] == "params.motor_r.K"
    assert bad["error_param"] == "motor.K" and bad["error_reason"] and "negative viscous friction" in bad["error"]
    assert bad["pos_err_max"] is None
    report = (out / "report.md").read_text()
    assert "## Failed cases" in report and "negative viscous friction" in report


def test_faulted_run_is_a_row_with_the_time_of_its_latch(tmp_path: Path) -> None:
    # A second segment at 1e300 m/s: the controller's commands overflow at its first tick
    # (t = 1.0 s) and the safe state latches one tick later (tick 10002 at 10 kHz, as for
    # `ddwmr run`). The ramp to it differs per case so that both cases are real runs.
    path = tmp_path / "fault.toml"
    path.write_text("""
controllers = ["average"]
metrics_from = 0.1
[base]
scenario = { name = "runaway", seconds = 1.2, rate_hz = 10000, trajectory = { segments = [
    [0.0, 1.0, 0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 0.0, 1e300, 0.0, 0.0]] } }
[[axes]]
path = "gains.average.K1"
values = [10.0, 15.0]
""")
    out = tmp_path / "out"
    done = cli(str(path), "--out", str(out), "--serial")
    assert done.returncode == 0, done.stderr  # a fault is data: the study goes on
    assert "0 failed, 2 latched a fault" in done.stderr
    for row in sweep.read_runs(out).to_pylist():
        assert row["status"] == "fault" and row["fault_count"] >= 1
        assert (row["fault_tick"], row["fault_t"]) == (10_002, 1.0002)
        assert "latched at t = 1.0002 s (tick 10002)" in row["error"]
    report = (out / "report.md").read_text()
    assert "latched at t = 1.0002 s" in report


def test_healthy_runs_have_no_latch(reference: tuple[Path, pa.Table]) -> None:
    _, table = reference
    assert set(table.column("fault_tick").to_pylist()) == {None}
    assert set(table.column("fault_t").to_pylist()) == {None}


def test_a_sensors_axis_takes_each_case_s_seed(tmp_path: Path) -> None:
    # The prototype's measurement chain with its ADC noise swept: the case's seed drives the
    # noise, so the same study seed gives the same results and another seed other ones.
    def study(seed: int) -> Path:
        path = tmp_path / f"sensors-{seed}.toml"
        path.write_text(f"""
controllers = ["average"]
seed = {seed}
metrics_from = 0.1
[base]
builtin = "nominal"
scenario = {{ seconds = 0.3, rate_hz = 10000, sensors = {{ preset = "prototype" }} }}
[[axes]]
path = "sensors.adc_v.noise"
values = [0.0354, 0.2]
""")
        return path

    def metrics(seed: int, name: str) -> dict[float, tuple[float, ...]]:
        out = tmp_path / name
        sweep.run_study(sweep.load(study(seed)), out, serial=True, progress=False)
        rows = sweep.read_runs(out).to_pylist()
        assert len(rows) == 2 and all(r["status"] == "ok" for r in rows), rows
        keys = ("pos_err_max", "v_err_rms_r", "omega_err_rms_r")
        return {r["sensors.adc_v.noise"]: tuple(r[k] for k in keys) for r in rows}

    a, again, other = metrics(11, "a"), metrics(11, "again"), metrics(12, "other")
    assert a == again
    assert all(a[n] != other[n] for n in a), (a, other)
    assert a[0.0354] != a[0.2]
