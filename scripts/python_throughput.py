"""Python overhead against the CLI (docs/performance.md, "Python"), two figures:

1. Batch throughput: the same 10 000-run quarter-car batch (studies/montecarlo/
   quarter-class-c.toml with runs = 10000) through `ridelab batch` (release CLI) and
   through one `ridelab.batch(...)` call, both on every core; runs per second of each
   and their ratio.
2. Single-run overhead: `Scenario.from_file(...).run()` plus a NumPy array of every
   channel for studies/model-comparison/quarter-bump-hole.toml, minus the run's own
   wall_time_s (median of repeats).

Usage: python scripts/python_throughput.py [--runs N] [--cli target/release/ridelab]
Needs the wheel installed (pip install ./crates/ridelab-py).
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import ridelab

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--cli", default=str(ROOT / "target" / "release" / "ridelab"))
    ap.add_argument("--repeats", type=int, default=200)
    a = ap.parse_args()

    src = ROOT / "studies" / "montecarlo" / "quarter-class-c.toml"
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        text = src.read_text()
        text = text.replace("runs = 1000", f"runs = {a.runs}")
        text = text.replace(
            'scenario = "../model-comparison/quarter-random.toml"',
            f'scenario = "{ROOT / "studies" / "model-comparison" / "quarter-random.toml"}"',
        )
        f = d / "b.toml"
        f.write_text(text)
        t = time.perf_counter()
        subprocess.run([a.cli, "batch", str(f), "--out", str(d / "out")], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        cli_s = time.perf_counter() - t
        t = time.perf_counter()
        b = ridelab.batch(f)
        py_s = time.perf_counter() - t
        assert len(b) == a.runs and b.failed == 0
        same = (d / "out" / "batch.csv").read_bytes()
        b.to_csv(d / "py.csv")
        assert (d / "py.csv").read_bytes() == same, "Python and CLI rows differ"
    print(f"batch of {a.runs} runs on {os.cpu_count()} cores: CLI {cli_s:.2f} s "
          f"({a.runs / cli_s:.0f} runs/s), Python {py_s:.2f} s ({a.runs / py_s:.0f} runs/s), "
          f"Python/CLI throughput {cli_s / py_s:.3f}")

    bump = ROOT / "studies" / "model-comparison" / "quarter-bump-hole.toml"
    extra = []
    for _ in range(a.repeats):
        t = time.perf_counter()
        r = ridelab.Scenario.from_file(bump).run()
        arrays = [r.t] + [r[c] for c in r.channels]
        total = time.perf_counter() - t
        extra.append(total - r.run_info["wall_time_s"])
        del arrays
    print(f"quarter-bump-hole: from_file + run + {len(r.channels) + 1} arrays beyond the run's "
          f"own wall_time_s: median {statistics.median(extra) * 1e3:.3f} ms, "
          f"p90 {sorted(extra)[int(0.9 * len(extra))] * 1e3:.3f} ms "
          f"(run itself {r.run_info['wall_time_s'] * 1e3:.2f} ms)")


if __name__ == "__main__":
    sys.exit(main())
