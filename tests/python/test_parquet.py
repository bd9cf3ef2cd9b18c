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
