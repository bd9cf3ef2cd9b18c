"""The Python package (crates/ridelab-py) against the CLI on the same inputs: the same
metrics, channels, linear model and batch table bit for bit, the same located errors as
exceptions with attributes, NumPy arrays without per-access copies, and the GIL released
during runs. Needs `pip install ./crates/ridelab-py` and the CLI binary in $RIDELAB
(default target/debug/ridelab).
"""

import csv
import signal
import sys
import time
import json
import os
import subprocess
import threading
import tomllib
from pathlib import Path

import numpy as np
import pytest

import ridelab

ROOT = Path(__file__).resolve().parents[2]
RIDELAB = os.environ.get("RIDELAB", str(ROOT / "target" / "debug" / "ridelab"))
BUMP = ROOT / "studies" / "model-comparison" / "quarter-bump-hole.toml"
FULL = ROOT / "studies" / "model-comparison" / "full-bump-hole.toml"


def cli(*args):
    subprocess.run([RIDELAB, *map(str, args)], check=True, capture_output=True)


def cli_run(tmp_path, scenario, *sets):
    out = tmp_path / "out"
    args = ["run", scenario, "--out", out]
    for s in sets:
        args += ["--set", s]
    cli(*args)
    metrics = json.loads((out / "metrics.json").read_text())
    with open(out / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    return metrics, rows


def test_run_equals_the_cli_bit_for_bit(tmp_path):
    metrics, rows = cli_run(tmp_path, BUMP, "vehicle.body.mass=350.0")
    r = ridelab.Scenario.from_file(BUMP, overrides={"vehicle.body.mass": 350.0}).run()
    assert r.metrics == metrics["metrics"]
    header = rows[0]
    assert header == ["t", *r.channels]
    data = np.array(rows[1:], dtype=float)
    assert np.array_equal(data[:, 0], r.t)
    for j, name in enumerate(r.channels, start=1):
        assert np.array_equal(data[:, j], r[name]), name
    info = r.run_info
    assert info["steps"] == metrics["run"]["steps"]
    assert info["rejected_steps"] == metrics["run"]["rejected_steps"]
    assert info["real_time_factor"] > 1.0
    assert r.units["body.heave_acc"] == "m/s^2" and r.units["t"] == "s"
    # Each access returns the same array object: the samples were moved in once.
    assert r["body.heave"] is r["body.heave"]
    assert isinstance(r["body.heave"], np.ndarray) and r["body.heave"].dtype == np.float64
    with pytest.raises(KeyError, match="no channel `body.heav`"):
        r["body.heav"]


def test_from_dict_is_from_file():
    d = tomllib.loads(BUMP.read_text())
    a = ridelab.Scenario.from_dict(d, base_dir=BUMP.parent, name=BUMP.stem).run()
    b = ridelab.Scenario.from_file(BUMP).run()
    assert a.metrics == b.metrics


def test_errors_carry_file_path_and_allowed():
    with pytest.raises(ridelab.ScenarioError) as e:
        ridelab.Scenario.from_file(BUMP, overrides={"vehicle.body.mass": -300.0})
    assert e.value.path == "vehicle.body.mass"
    assert e.value.file.endswith("quarter-bump-hole.toml")
    assert "vehicle.body.mass" in str(e.value) and "quarter-bump-hole.toml" in str(e.value)
    with pytest.raises(ridelab.ScenarioError) as e:
        ridelab.Scenario.from_file(BUMP, overrides={"simulation.integrator": "euler"})
    assert e.value.path == "simulation.integrator"
    assert "dopri5" in e.value.allowed and "rk4" in e.value.allowed
    with pytest.raises(ridelab.ScenarioError, match="No such file"):
        ridelab.Scenario.from_file(ROOT / "no-such.toml")
    with pytest.raises(TypeError, match="vehicle.body.mass"):
        ridelab.Scenario.from_file(BUMP, overrides={"vehicle.body.mass": object()})
    assert issubclass(ridelab.ScenarioError, ridelab.Error)
    # A run that fails numerically is a SimulationError, located at the extreme input
    # value that most likely caused it (a 1e300 N·s/m damper: step-size underflow).
    s = ridelab.Scenario.from_file(
        BUMP, overrides={"vehicle.corner_defaults.damper.coefficient": 1e300}
    )
    with pytest.raises(ridelab.SimulationError) as e:
        s.run()
    assert e.value.path == "vehicle.corner_defaults.damper.coefficient"
    assert "step size underflow" in str(e.value) and "most likely cause" in str(e.value)


def test_linear_equals_the_cli_and_python_control():
    out = subprocess.run([RIDELAB, "linear", FULL, "--json"], check=True, capture_output=True)
    ref = json.loads(out.stdout)
    lin = ridelab.Scenario.from_file(FULL).linear()
    assert lin.states == ref["states"] and lin.inputs == ref["inputs"]
    assert np.array_equal(lin.A, np.array(ref["A"])) and np.array_equal(lin.B, np.array(ref["B"]))
    assert lin.C.shape == (len(lin.outputs), len(lin.states))
    sys = lin.to_control()
    assert sys.input_labels == [n.replace(".", "_") for n in lin.inputs]
    assert sys.state_labels == [n.replace(".", "_") for n in lin.states]
    poles = np.sort_complex(sys.poles())
    eig = np.sort_complex(np.linalg.eigvals(lin.A))
    assert np.allclose(poles, eig, rtol=1e-10)
    # Every mode's eigenvalue is a pole (one per conjugate pair).
    for m in lin.modes:
        assert np.min(np.abs(poles - m["eigenvalue"])) < 1e-8 * abs(m["eigenvalue"])


@pytest.mark.parametrize("study", ["quarter-random", "quarter-bump-hole"])
def test_python_control_forced_response_equals_the_run(study):
    """linear().to_control() driven by control.forced_response with the recorded road
    gives the run's states: within 1e-3 of each state's peak at 1 kHz (forced_response
    holds the input first-order between samples, the run sees the road itself) and
    within 1e-6 at 30 kHz, with reference tolerances (docs/scenarios.md, rtol)."""
    import control

    f = ROOT / "studies" / "model-comparison" / f"{study}.toml"
    worst = {}
    for rate in (1000.0, 30000.0):
        s = ridelab.Scenario.from_file(
            f,
            overrides={
                "simulation.output_rate": rate,
                "simulation.duration": 2.0,
                "simulation.rtol": 1e-10,
                "simulation.atol": 1e-13,
            },
        )
        r = s.run()
        lin = s.linear()
        u = np.vstack([r[n] for n in lin.inputs])
        resp = control.forced_response(lin.to_control(), T=r.t, U=u, X0=np.zeros(len(lin.states)))
        worst[rate] = max(
            np.max(np.abs(resp.states[k] - r[n])) / np.max(np.abs(r[n]))
            for k, n in enumerate(lin.states)
        )
    assert worst[1000.0] < 1e-3, worst
    assert worst[30000.0] < 1e-6, worst
    # The 1 kHz difference is the input hold, which a finer output grid removes.
    assert worst[30000.0] < worst[1000.0] / 100, worst


def test_design_lqr_equals_the_cli_and_python_control():
    import control

    f = ROOT / "studies" / "active-quarter-car" / "lqr.toml"
    out = subprocess.run([RIDELAB, "design", "lqr", f, "--json"], check=True, capture_output=True)
    ref = json.loads(out.stdout)
    s = ridelab.Scenario.from_file(f)
    d = ridelab.design.lqr(s)
    assert d.states == ref["states"] and d.inputs == ref["inputs"]
    for k in ["A", "B", "Q", "R", "N", "K", "P"]:
        assert np.array_equal(getattr(d, k), np.array(ref[k])), k
    assert d.riccati_residual == ref["riccati_residual"] < 1e-10
    eig = np.array([complex(*e) for e in ref["closed_loop_eigenvalues"]])
    assert np.array_equal(np.array(d.closed_loop_eigenvalues), eig)
    # python-control's own Riccati solver (SLICOT/SciPy) on the same weights.
    K, P, E = control.lqr(d.A, d.B, d.Q, d.R, d.N)
    assert np.allclose(d.K, K, rtol=1e-7, atol=1e-9 * np.abs(K).max())
    assert np.allclose(np.sort_complex(d.closed_loop_eigenvalues), np.sort_complex(E), rtol=1e-7)
    # Weights given here replace the table's; a heavier force weight gives a smaller gain.
    soft = ridelab.design.lqr(s, input_weight=100 * ref["R"][0][0])
    assert np.abs(soft.K).max() < np.abs(d.K).max()
    with pytest.raises(ridelab.ScenarioError, match="unknown output channel") as e:
        ridelab.design.lqr(s, outputs={"body.nope": 1.0})
    assert e.value.path == "design.lqr.outputs.body.nope"
    with pytest.raises(ridelab.ScenarioError, match="actuators"):
        ridelab.design.lqr(ridelab.Scenario.from_file(BUMP), outputs={"body.heave_acc": 1.0})


def optimize_file(tmp_path, method="cma-es", evaluations=40):
    scenario = ROOT / "studies" / "model-comparison" / "quarter-random.toml"
    objective = (
        'objective = "body.heave_acc.wk_rms"'
        if method != "nsga2"
        else 'objectives = ["body.heave_acc.wk_rms", "wheel.tire_force.rel_rms"]\npopulation = 8'
    )
    p = tmp_path / f"{method}.toml"
    p.write_text(
        f"""schema_version = 1
scenario = "{scenario}"
seed = 5
[set]
"road.profile.class" = "C"
"simulation.duration" = 2.0
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
low = 200.0
high = 8000.0
scale = "log"
[optimize]
method = "{method}"
{objective}
constraints = ["wheel.travel.peak <= 0.08"]
max_evaluations = {evaluations}
"""
    )
    return p


def test_optimize_equals_ridelab_optimize(tmp_path):
    f = optimize_file(tmp_path)
    out = tmp_path / "out"
    cli("optimize", f, "--out", out)
    doc = json.loads((out / "optimization.json").read_text())
    with open(out / "evaluations.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    r = ridelab.optimize(f, threads=2)
    assert r.termination == doc["termination"] and r.generations == doc["generations"]
    assert r.best["evaluation"] == doc["best"]["evaluation"]
    assert r.best["parameters"] == doc["best"]["parameters"]
    assert r.best["objectives"] == doc["best"]["objectives"]
    assert r.best["metrics"] == doc["best"]["metrics"]
    assert r.baseline["parameters"] == doc["baseline"]["parameters"]
    # Every evaluation's objective equals the CLI table's (the baseline is the last row).
    cli_obj = [float(x["objective"]) if x["objective"] else np.inf for x in rows]
    assert list(r.objectives[:, 0]) == cli_obj
    assert len(r.evaluations) == len(rows) == 41
    # The best design as a scenario reproduces its metrics.
    again = r.best_scenario().run()
    assert again.metrics["body.heave_acc.wk_rms"] == r.best["objectives"][0]
    assert again.metrics["wheel.travel.peak"] <= 0.08
    front = ridelab.optimize(optimize_file(tmp_path, "nsga2", 24)).front
    assert len(front) >= 2 and all(p["feasible"] for p in front)
    assert all(a["objectives"][0] <= b["objectives"][0] for a, b in zip(front, front[1:]))
    bad = tmp_path / "bad.toml"
    bad.write_text(f.read_text().replace('"body.heave_acc.wk_rms"', '"body.heave_acc.wk_rms +"'))
    with pytest.raises(ridelab.ScenarioError) as e:
        ridelab.optimize(bad)
    assert e.value.path == "optimize.objective"


@pytest.mark.parametrize(
    "study, sets",
    [("halfcar-mr-ts", {"validation.duration": 0.5}), ("ts-affine-example", {})],
)
def test_ts_build_and_validate_equal_ridelab_ts(tmp_path, study, sets):
    f = ROOT / "studies" / study / "model.toml"
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    cli("ts", "build", f, "--out", tmp_path / "b", *args)
    model = ridelab.ts.build(f, overrides=sets)
    assert model.to_json() == json.loads((tmp_path / "b" / "ts_model.json").read_text())
    assert len(model.rules) == 2 ** len(model.premises)
    r0 = model.rules[0]
    assert r0["A"].shape == (len(model.states), len(model.states))
    cli("ts", "validate", f, "--out", tmp_path / "v", *args)
    want = json.loads((tmp_path / "v" / "validation.json").read_text())
    got = ridelab.ts.validate(f, overrides=sets)
    assert set(got) == set(want)
    for case, run in got.items():
        assert run["errors"] == want[case], case
        assert run["nonlinear"].shape == run["ts"].shape == (len(run["names"]), len(run["t"]))
    if not ridelab.ts.HAS_LMI:
        with pytest.raises(ridelab.Error, match="lmi"):
            ridelab.ts.synthesize(f)


def batch_file(tmp_path, runs=16):
    scenario = ROOT / "studies" / "model-comparison" / "quarter-random.toml"
    p = tmp_path / "b.toml"
    p.write_text(
        f"""schema_version = 1
scenario = "{scenario}"
runs = {runs}
seed = 4
metrics = ["body.heave_acc.wk_rms", "wheel.tire_force.rel_rms"]
[set]
"simulation.duration" = 0.3
[[parameter]]
path = "vehicle.body.mass"
distribution = "normal"
mean = 300.0
std = 30.0
"""
    )
    return p


def test_batch_equals_the_cli_and_resumes(tmp_path):
    f = batch_file(tmp_path)
    out = tmp_path / "out"
    cli("batch", f, "--out", out)
    with open(out / "batch.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    b1 = ridelab.batch(f, threads=1)
    b2 = ridelab.batch(f, threads=2)
    cols = b1.columns()
    assert list(cols["run"]) == list(range(16))
    for name in ["vehicle.body.mass", "body.heave_acc.wk_rms", "wheel.tire_force.rel_rms"]:
        assert [float(r[name]) for r in rows] == list(cols[name]), name
        assert np.array_equal(cols[name], b2.columns()[name])
    assert b1.units["body.heave_acc.wk_rms"] == "m/s^2"
    df = b1.to_pandas()
    assert df.shape[0] == 16 and df.attrs["units"]["wheel.tire_force.rel_rms"] == "1"
    journal = tmp_path / "j"
    first = ridelab.batch(f, journal=journal)
    again = ridelab.batch(f, journal=journal)
    assert first.resumed == 0 and again.resumed == 16
    assert np.array_equal(again.columns()["body.heave_acc.wk_rms"], cols["body.heave_acc.wk_rms"])
    with pytest.raises(ridelab.ScenarioError, match="runs"):
        bad = tmp_path / "bad.toml"
        bad.write_text(f.read_text().replace("runs = 16", "runs = 0"))
        ridelab.batch(bad)


def test_montecarlo_and_tables_equal_ridelab_montecarlo(tmp_path):
    f = batch_file(tmp_path, runs=40)
    out = tmp_path / "mc"
    cli("montecarlo", f, "--out", out)
    want = json.loads((out / "montecarlo.json").read_text())["metrics"]
    mc = ridelab.montecarlo(f, threads=2)
    assert set(mc.statistics) == set(want)
    for name, s in mc.statistics.items():
        w = want[name]
        assert s["unit"] == w["unit"] and s["n"] == w["n"] == 40
        for k in ["mean", "std", "sem", "min", "max"]:
            assert s[k] == w[k], (name, k)
        assert list(s["mean_ci95"]) == w["mean_ci95"]
        assert s["percentiles"] == w["percentiles"]
    df = mc.to_pandas()
    assert df.loc["body.heave_acc.wk_rms", "p95"] == want["body.heave_acc.wk_rms"]["percentiles"]["p95"]
    # The batch's own tables are the CLI's, byte for byte.
    b = tmp_path / "b"
    cli("batch", f, "--out", b)
    mc.batch.to_csv(tmp_path / "t.csv")
    mc.batch.to_parquet(tmp_path / "t.parquet")
    assert (tmp_path / "t.csv").read_bytes() == (b / "batch.csv").read_bytes()
    assert (tmp_path / "t.parquet").read_bytes() == (b / "batch.parquet").read_bytes()
    assert not list(tmp_path.glob(".t.*")), "a temporary file was left behind"
    with pytest.raises(OSError, match="nowhere"):
        mc.batch.to_csv(tmp_path / "nowhere" / "t.csv")


def test_runs_release_the_gil():
    s = ridelab.Scenario.from_file(FULL, overrides={"simulation.duration": 20.0})
    done = threading.Event()
    result = {}

    def work():
        result["r"] = s.run()
        done.set()

    t = threading.Thread(target=work)
    t.start()
    spins = 0
    while not done.is_set():
        spins += 1
    t.join()
    # Holding the GIL for the whole run would leave this thread a handful of turns.
    assert spins > 10_000, spins
    assert result["r"].run_info["duration_s"] == 20.0


def test_to_polars_and_pandas_frames():
    r = ridelab.Scenario.from_file(BUMP).run()
    df = r.to_pandas()
    assert list(df.columns) == ["t", *r.channels]
    assert df.attrs["units"]["body.heave"] == "m"
    pf = r.to_polars()
    assert pf.columns == ["t", *r.channels]
    assert np.array_equal(pf["body.heave"].to_numpy(), r["body.heave"])


def test_ctrl_c_stops_a_batch_which_then_resumes(tmp_path):
    f = batch_file(tmp_path, runs=300)
    journal = tmp_path / "journal"
    code = f"import ridelab; ridelab.batch({str(f)!r}, journal={str(journal)!r}, threads=2)"
    p = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not journal.exists() or journal.read_bytes().count(b"\n") < 12:
        assert p.poll() is None, "the batch ended before it could be interrupted"
        assert time.time() - t0 < 120
        time.sleep(0.01)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert p.returncode != 0 and "KeyboardInterrupt" in err, err
    kept = journal.read_bytes().count(b"\n") - 2
    assert 0 < kept < 300
    resumed = ridelab.batch(f, journal=journal)
    assert resumed.resumed == kept and len(resumed) == 300
    whole = ridelab.batch(f)
    for name in ["vehicle.body.mass", "body.heave_acc.wk_rms"]:
        assert np.array_equal(resumed.columns()[name], whole.columns()[name])


def test_road_response_equals_ridelab_freq(tmp_path):
    out = tmp_path / "freq"
    cli("freq", FULL, "--out", out, "--from", "0.5", "--to", "20", "--points", "7")
    with open(out / "frequency_response.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    f = [float(r["f_hz"]) for r in rows]
    lin = ridelab.Scenario.from_file(FULL).linear()
    h = lin.road_response(f, "rl")
    assert h.shape == (7, len(lin.outputs)) and h.dtype == np.complex128
    k = lin.outputs.index("body.heave_acc")
    mag = [float(r["body.heave_acc/rl.road.mag"]) for r in rows]
    phase = [float(r["body.heave_acc/rl.road.phase_deg"]) for r in rows]
    # The same complex numbers; |.| by NumPy and by num-complex may differ in the last ulp.
    assert np.allclose(np.abs(h[:, k]), mag, rtol=1e-14, atol=0)
    assert np.allclose(np.degrees(np.angle(h[:, k])), phase, atol=1e-9)
    # Scenario.freq is the CLI's grid and responses, every corner.
    fr = ridelab.Scenario.from_file(FULL).freq(0.5, 20.0, 7)
    assert list(fr["f_hz"]) == f and set(lin.corners) <= set(fr) and fr["outputs"] == lin.outputs
    assert np.array_equal(fr["rl"], h)
    with pytest.raises(ValueError, match="points"):
        ridelab.Scenario.from_file(FULL).freq(points=1)
    with pytest.raises(KeyError, match="no corner `wheel`"):
        lin.road_response(f, "wheel")
    with pytest.raises(ValueError, match="f_hz"):
        lin.road_response([0.0], "fl")


def test_sweep_equals_ridelab_sweep(tmp_path):
    study = ROOT / "studies" / "sensitivity" / "suspension-damping.toml"
    out = tmp_path / "sweep"
    cli("sweep", study, "--out", out)
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    sw = ridelab.sweep(study)
    cols = sw.columns()
    assert len(sw) == len(rows) == 5
    path = "vehicle.corner_defaults.damper.coefficient"
    assert sw.parameters == [path]
    assert [float(r[path]) for r in rows] == list(cols[path])
    for m in ["body.heave_acc.rms", "wheel.travel.peak", "wheel.tire_force.rel_rms"]:
        assert [float(r[m]) for r in rows] == list(cols[m]), m
    assert sw.runs[2].metrics["body.heave_acc.rms"] == cols["body.heave_acc.rms"][2]


def test_compare_equals_ridelab_compare(tmp_path):
    study = ROOT / "studies" / "model-comparison" / "compare-bump-hole.toml"
    out = tmp_path / "cmp"
    cli("compare", study, "--out", out)
    with open(out / "comparison.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    c = ridelab.compare(study)
    cols = c.columns()
    assert c.configs == [r["config"] for r in rows] == list(cols["config"])
    assert c.baseline in c.configs
    checked = 0
    for name in rows[0]:
        if name == "config":
            continue
        want = [float(r[name]) if r[name] else np.nan for r in rows]
        assert np.array_equal(np.array(want), cols[name], equal_nan=True), name
        checked += 1
    assert checked > 20
    df = c.to_pandas()
    assert list(df.index) == c.configs
    assert c.runs[0].metrics["body.heave_acc.rms"] == cols["body.heave_acc.rms"][0]
