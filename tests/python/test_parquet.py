"""batch.parquet as outside readers see it: pyarrow, pandas and polars read the file
ridelab writes, with the same columns and values as batch.csv and every unit in the
field metadata. ridelab is the binary in $RIDELAB (default target/debug/ridelab).
"""

import csv
import json
import os
import subprocess
from pathlib import Path

import pandas as pd
import polars as pl
import pyarrow.parquet as pq
import pytest

ROOT = Path(__file__).resolve().parents[2]
RIDELAB = os.environ.get("RIDELAB", str(ROOT / "target" / "debug" / "ridelab"))


@pytest.fixture(scope="module")
def batch_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("batch")
    scenario = ROOT / "studies" / "model-comparison" / "quarter-random.toml"
    spec = tmp / "b.toml"
    spec.write_text(
        f"""schema_version = 1
name = "pyarrow"
scenario = "{scenario}"
runs = 12
seed = 3
[set]
"simulation.duration" = 0.3
[[parameter]]
path = "vehicle.body.mass"
distribution = "uniform"
low = 250.0
high = 350.0
# Negative stiffness in some runs: failed rows with an error text.
[[parameter]]
path = "vehicle.corner_defaults.spring.stiffness"
distribution = "uniform"
low = -5000.0
high = 20000.0
"""
    )
    out = tmp / "out"
    subprocess.run([RIDELAB, "batch", str(spec), "--out", str(out)], check=True)
    return out


def csv_rows(d):
    with open(d / "batch.csv", newline="") as f:
        return list(csv.reader(f))


def test_pyarrow_reads_columns_values_and_units(batch_dir):
    table = pq.read_table(batch_dir / "batch.parquet")
    rows = csv_rows(batch_dir)
    header, body = rows[0], rows[1:]
    assert table.column_names == header
    assert table.num_rows == len(body) == 12
    meta = json.loads((batch_dir / "batch.json").read_text())
    units = {m["name"]: m["unit"] for m in meta["metrics"]}
    schema = table.schema
    for name, unit in units.items():
        assert schema.field(name).metadata[b"unit"].decode() == unit
    assert schema.field("body.heave_acc.wk_rms").metadata[b"unit"] == b"m/s^2"
    file_meta = pq.read_metadata(batch_dir / "batch.parquet").metadata
    assert file_meta[b"batch"] == b"pyarrow" and file_meta[b"seed"] == b"3"
    data = table.to_pydict()
    statuses = set(data["status"])
    assert statuses == {"ok", "failed"}, statuses
    for i, row in enumerate(body):
        for j, name in enumerate(header):
            got, text = data[name][i], row[j]
            if text == "":
                assert got is None, (name, i)
            elif name in ("status", "error"):
                assert got == text
            else:
                # Shortest round-trip decimal in the CSV, the same double in Parquet.
                assert float(got) == float(text), (name, i, got, text)


def test_pandas_and_polars_read_it(batch_dir):
    df = pd.read_parquet(batch_dir / "batch.parquet")
    assert list(df["run"]) == list(range(12))
    ok = df[df["status"] == "ok"]
    assert ok["body.heave_acc.wk_rms"].notna().all()
    assert df[df["status"] == "failed"]["error"].str.contains("stiffness").all()
    pf = pl.read_parquet(batch_dir / "batch.parquet")
    assert pf.shape == df.shape
    assert pf["vehicle.body.mass"].to_list() == df["vehicle.body.mass"].to_list()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A full-car run with both time-series files, a channel selection and decimation."""
    out = tmp_path_factory.mktemp("run") / "out"
    scenario = ROOT / "studies" / "model-comparison" / "full-bump-hole.toml"
    subprocess.run(
        [
            RIDELAB, "run", str(scenario), "--out", str(out), "--format", "both",
            "--set", "simulation.duration=60",
            "--set", 'output.channels=["body.*", "*.tire_force"]',
            "--set", "output.decimation=3",
        ],
        check=True,
        capture_output=True,
    )
    return out


def test_timeseries_parquet_matches_the_csv_and_channels_json(run_dir):
    table = pq.read_table(run_dir / "timeseries.parquet")
    channels = json.loads((run_dir / "channels.json").read_text())
    assert table.column_names == [c["name"] for c in channels]
    assert table.column_names[0] == "t"
    assert "fl.tire_force" in table.column_names and "fl.travel" not in table.column_names
    for field, ch in zip(table.schema, channels):
        assert field.metadata[b"unit"].decode() == ch["unit"]
        assert field.metadata[b"description"].decode() == ch["description"]
    # 60 s at 1 kHz, every third sample: t = 0, 0.003, ..., 60 -> 20001 rows, two row
    # groups of at most 16384 rows.
    assert table.num_rows == 20001
    assert pq.ParquetFile(run_dir / "timeseries.parquet").num_row_groups == 2
    with open(run_dir / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == table.column_names
    assert len(rows) - 1 == table.num_rows
    frame = table.to_pandas()
    for name in table.column_names:
        csv_values = [float(r[rows[0].index(name)]) for r in rows[1:]]
        # The CSV holds the shortest round-trip text of the same doubles.
        assert frame[name].tolist() == csv_values, name
    meta = pq.read_metadata(run_dir / "timeseries.parquet").metadata
    assert meta[b"decimation"] == b"3"
    assert meta[b"scenario"] == b"full-bump-hole"
    # pandas and polars read it too.
    assert pd.read_parquet(run_dir / "timeseries.parquet").shape == frame.shape
    assert pl.read_parquet(run_dir / "timeseries.parquet").shape == frame.shape


def test_metrics_use_every_sample_whatever_the_files_hold(run_dir, tmp_path):
    """The same run without selection or decimation has the same metrics."""
    out = tmp_path / "all"
    scenario = ROOT / "studies" / "model-comparison" / "full-bump-hole.toml"
    subprocess.run(
        [RIDELAB, "run", str(scenario), "--out", str(out), "--set", "simulation.duration=60"],
        check=True,
        capture_output=True,
    )
    a = json.loads((run_dir / "metrics.json").read_text())["metrics"]
    b = json.loads((out / "metrics.json").read_text())["metrics"]
    assert a == b
    assert "fl.travel.rms" in a
