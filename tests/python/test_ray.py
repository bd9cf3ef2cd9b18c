"""The Ray backend on a real local Ray cluster (started here: `ray.init(num_cpus=2)`):
the same rows as the local backend, bit for bit, whatever the chunking; a worker that
dies is retried and no row is lost or doubled; a driver killed mid-batch and started
again continues from the journal. Needs ray (tests/python/requirements.txt).
"""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pyarrow as pa
import pytest
import ray

import ridelab

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "studies" / "model-comparison" / "quarter-random.toml"


@pytest.fixture(scope="module")
def cluster():
    # One node on this machine; no other host joins. (Ray 2.61 reports the node by its
    # interface address even when asked for 127.0.0.1; docs/distributed.md.)
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    ctx = ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    yield ctx.address_info["gcs_address"]
    ray.shutdown()


def batch_file(tmp_path, runs):
    p = tmp_path / "b.toml"
    p.write_text(
        f"""schema_version = 1
scenario = "{SCENARIO}"
runs = {runs}
seed = 21
metrics = ["body.*", "wheel.tire_force.rel_rms"]
[set]
"simulation.duration" = 0.3
[[parameter]]
path = "vehicle.body.mass"
distribution = "normal"
mean = 200.0
std = 150.0
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
distribution = "log-uniform"
low = 500.0
high = 4000.0
"""
    )
    return p


def tables(result, tmp_path, tag):
    """batch.csv and batch.parquet of a result, as bytes."""
    csv, pq = tmp_path / f"{tag}.csv", tmp_path / f"{tag}.parquet"
    result.to_csv(csv)
    result.to_parquet(pq)
    return csv.read_bytes(), pq.read_bytes()


def test_ray_gives_the_local_rows_whatever_the_chunks(cluster, tmp_path):
    f = batch_file(tmp_path, 37)
    local = ridelab.batch(f)
    assert local.complete and local.failed > 0, "the batch should hold failed runs too"
    want = tables(local, tmp_path, "local")
    for size in (7, 1, None):
        seen = []
        r = ridelab.batch(
            f, backend="ray", chunk_size=size, on_progress=lambda d, n: seen.append((d, n))
        )
        assert r.complete and len(r) == 37 and r.failed == local.failed
        assert tables(r, tmp_path, f"ray{size}") == want, f"chunk_size={size}"
        assert seen[0] == (0, 37) and seen[-1] == (37, 37)
        assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))
    # A chunk's bytes are an Arrow table any Arrow reader opens.
    s = ridelab.BatchSession(f)
    t = pa.ipc.open_stream(ridelab.run_chunk(s.payload, [3, 1, 2])).read_all()
    assert t.column("run").to_pylist() == [3, 1, 2]
    assert t.schema.field("body.heave_acc.wk_rms").metadata[b"unit"] == b"m/s^2"


def test_a_killed_worker_is_retried_and_no_row_is_lost_or_doubled(cluster, tmp_path):
    f = batch_file(tmp_path, 40)
    marks = tmp_path / "marks"
    marks.mkdir()

    def dies_once(payload, runs, threads):
        # The first attempt at the chunks starting at runs 10 and 30 kills its own
        # worker process, as a node lost mid-task would.
        mark = marks / str(runs[0])
        if runs[0] in (10, 30) and not mark.exists():
            mark.touch()
            os.kill(os.getpid(), signal.SIGKILL)
        return ridelab.run_chunk(payload, runs, threads)

    journal = tmp_path / "journal"
    r = ridelab.batch(f, journal=journal, backend="ray", chunk_size=10, task=dies_once)
    assert sorted(p.name for p in marks.iterdir()) == ["10", "30"]
    assert r.complete and len(r) == 40
    assert list(r.columns()["run"]) == list(range(40))
    assert tables(r, tmp_path, "ray") == tables(ridelab.batch(f), tmp_path, "local")
    # Every run is in the journal once (two header lines, then one line per run).
    assert journal.read_bytes().count(b"\n") == 2 + 40


def test_a_killed_driver_continues_from_its_journal(cluster, tmp_path):
    f = batch_file(tmp_path, 60)
    journal = tmp_path / "journal"
    driver = textwrap.dedent(
        f"""
        import time, ray, ridelab
        ray.init(address={cluster!r}, logging_level="WARNING")
        def slow(payload, runs, threads):
            time.sleep(0.5)
            return ridelab.run_chunk(payload, runs, threads)
        ridelab.batch({str(f)!r}, journal={str(journal)!r}, backend="ray",
                      chunk_size=5, task=slow)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", driver], stderr=subprocess.PIPE)
    t0 = time.time()
    while not journal.exists() or journal.read_bytes().count(b"\n") < 2 + 10:
        assert p.poll() is None, p.stderr.read().decode()
        assert time.time() - t0 < 120, "the driver placed no rows"
        time.sleep(0.02)
    p.kill()
    p.wait()
    kept = journal.read_bytes().count(b"\n") - 2
    assert 10 <= kept < 60
    r = ridelab.batch(f, journal=journal, backend="ray", chunk_size=5)
    assert r.resumed == kept and r.complete and len(r) == 60
    assert tables(r, tmp_path, "ray") == tables(ridelab.batch(f), tmp_path, "local")


def test_errors_are_clear(cluster, tmp_path):
    f = batch_file(tmp_path, 12)
    with pytest.raises(ValueError, match="allowed: local, ray"):
        ridelab.batch(f, backend="dask")
    with pytest.raises(ValueError, match="chunk_size"):
        ridelab.batch(f, backend="ray", chunk_size=0)
    s = ridelab.BatchSession(f)
    with pytest.raises(ridelab.ScenarioError, match="different ridelab builds"):
        ridelab.run_chunk(s.payload.replace("0.3", "0.31", 1), [0])
    with pytest.raises(ridelab.ScenarioError, match="not an Arrow IPC stream"):
        s.add(b"junk")
    with pytest.raises(ridelab.ScenarioError, match="outside the batch"):
        ridelab.run_chunk(s.payload, [12])

    def fails(payload, runs, threads):
        if 6 in runs:
            raise RuntimeError("disk full on node 3")
        return ridelab.run_chunk(payload, runs, threads)

    journal = tmp_path / "journal"
    with pytest.raises(ridelab.Error, match="runs 6 to 8 failed on Ray.*disk full"):
        ridelab.batch(f, journal=journal, backend="ray", chunk_size=3, task=fails)
    # What finished is kept; the same call without the fault completes the batch.
    r = ridelab.batch(f, journal=journal, backend="ray", chunk_size=3)
    assert r.complete and 0 < r.resumed < 12


def test_optimize_on_ray_equals_local_even_with_a_killed_worker(cluster, tmp_path):
    f = tmp_path / "o.toml"
    f.write_text(
        f"""schema_version = 1
scenario = "{SCENARIO}"
seed = 5
[set]
"road.profile.class" = "C"
"simulation.duration" = 2.0
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
low = 200.0
high = 8000.0
scale = "log"
[[parameter]]
path = "vehicle.corner_defaults.spring.stiffness"
low = 10000.0
high = 40000.0
[optimize]
method = "nsga2"
objectives = ["body.heave_acc.wk_rms", "wheel.tire_force.rel_rms"]
constraints = ["wheel.travel.peak <= 0.08"]
population = 8
max_evaluations = 32
"""
    )
    local = ridelab.optimize(f)
    marks = tmp_path / "marks"
    marks.mkdir()

    def dies_once(payload, asks, threads):
        mark = marks / str(asks[0][0])
        # Evaluations are runs 1 to 32 (run 0 is the baseline): the second generation's
        # chunks start at runs 9, 12 and 15.
        if asks[0][0] == 12 and not mark.exists():
            mark.touch()
            os.kill(os.getpid(), signal.SIGKILL)
        return ridelab.run_chunk_at(payload, asks, threads)

    r = ridelab.optimize(f, backend="ray", chunk_size=3, task=dies_once)
    assert (marks / "12").exists()
    assert r.objectives.tobytes() == local.objectives.tobytes()
    assert [p["evaluation"] for p in r.front] == [p["evaluation"] for p in local.front]
    assert r.termination == local.termination
