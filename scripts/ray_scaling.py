"""Scaling of the Ray backend on this machine (docs/distributed.md, "Measured"):
the 1000-run quarter-car Monte Carlo (studies/montecarlo/quarter-class-c.toml) on a
local Ray cluster of 1 and of 2 CPUs (default chunks), beside the local backend on 1 and
2 threads; then the overhead per task: the same 200 runs in chunks of 1 and of 100.
Every Ray result is checked equal to the local one.

Usage: python scripts/ray_scaling.py   (needs ray and the wheel installed)
"""

import time
from pathlib import Path

import ray

import ridelab

ROOT = Path(__file__).resolve().parents[1]
MC = ROOT / "studies" / "montecarlo" / "quarter-class-c.toml"


def timed(f):
    t = time.perf_counter()
    r = f()
    return r, time.perf_counter() - t


def main():
    local = {}
    for threads in (1, 2):
        local[threads], s = timed(lambda: ridelab.batch(MC, threads=threads))
        print(f"local, {threads} thread(s): {s:.2f} s, {1000 / s:.0f} runs/s")
    want = local[1].columns()["body.heave_acc.wk_rms"].tobytes()
    for cpus in (1, 2):
        ray.init(num_cpus=cpus, include_dashboard=False, logging_level="ERROR")
        # Warm the workers (process start, import of ridelab) before timing.
        ridelab.batch(MC, backend="ray", chunk_size=1000 // cpus)
        r, s = timed(lambda: ridelab.batch(MC, backend="ray"))
        assert r.columns()["body.heave_acc.wk_rms"].tobytes() == want
        print(f"ray, {cpus} CPU(s), default chunks: {s:.2f} s, {1000 / s:.0f} runs/s")
        if cpus == 2:
            small = ROOT / "target" / "ray-scaling-200.toml"
            small.write_text(MC.read_text().replace("runs = 1000", "runs = 200").replace(
                '"../model-comparison/', f'"{ROOT / "studies" / "model-comparison"}/'))
            _, one = timed(lambda: ridelab.batch(small, backend="ray", chunk_size=1))
            _, hundred = timed(lambda: ridelab.batch(small, backend="ray", chunk_size=100))
            per = (one - hundred) * cpus / (200 - 2)
            print(f"ray, 2 CPUs, 200 runs: chunks of 1 {one:.2f} s, of 100 {hundred:.2f} s: "
                  f"about {per * 1e3:.1f} ms of a CPU per task")
            small.unlink()
        ray.shutdown()


if __name__ == "__main__":
    main()
