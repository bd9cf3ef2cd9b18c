"""ridelab's FMUs in FMPy (the FMI 2.0 co-simulation importer): FMPy's validator, the
plant FMU against the native run (own road, and fed the recorded road), study 001's
plant and controller connected by a Python master, and broken call sequences.

The FMUs are written by `ridelab fmu build` (the binary in $RIDELAB, default
target/debug/ridelab, with target/debug/libridelab_fmu.so beside it: `cargo test`
builds both). docs/fmi.md quotes the numbers these tests print.
"""

import ctypes
import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ROOT / "studies"
RIDELAB = os.environ.get("RIDELAB", str(ROOT / "target" / "debug" / "ridelab"))

FULL = STUDIES / "model-comparison" / "full-random.toml"
SEDAN = STUDIES / "fullcar-mr-fuzzy" / "sedan-mr.toml"
MCPHERSON = STUDIES / "mcpherson" / "mcpherson-bump-hole.toml"
# Study 001's controller as compare.toml configures it ("fuzzy+clipped").
FUZZY = (
    'control={type="semi-active", sample_time=0.001, command="clipped-optimal", '
    'law={type="fuzzy", file="fuzzy.toml", inputs={deflection="travel", velocity="travel_vel"}, '
    "input_gains={deflection=0.1, velocity=0.25}, output_gain=0.5}}"
)
TIGHT = ["simulation.rtol=1e-10", "simulation.atol=1e-13"]
STEP = 1e-3


def sets(values):
    return [a for v in values for a in ("--set", v)]


def build(tmp, scenario, name, kind="plant", set_=()):
    out = tmp / f"{name}.fmu"
    subprocess.run(
        [RIDELAB, "fmu", "build", str(scenario), "--out", str(out), "--force", "--kind", kind, *sets(set_)],
        check=True,
        capture_output=True,
    )
    return out


def native(tmp, scenario, name, set_=()):
    out = tmp / f"native-{name}"
    subprocess.run(
        [RIDELAB, "run", str(scenario), "--out", str(out), "--force", *sets(set_)],
        check=True,
        capture_output=True,
    )
    return pd.read_csv(out / "timeseries.csv")


def channels(fmu):
    md = read_model_description(str(fmu))
    return [
        v.name
        for v in md.modelVariables
        if v.causality == "output" and not v.name.startswith("state.")
    ]


def worst(result, ref, names):
    """Largest |FMU - native| relative to the channel's peak, and its channel."""
    n = min(len(result[names[0]]), len(ref))
    rel = {}
    for c in names:
        peak = np.max(np.abs(ref[c].to_numpy()))
        if peak > 0:
            rel[c] = np.max(np.abs(result[c][:n] - ref[c].to_numpy()[:n])) / peak
    c = max(rel, key=rel.get)
    return rel[c], c


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("fmu")


@pytest.fixture(scope="module")
def sedan_cases(tmp):
    """The sedan at a mid-range 1 A command on its rough road with the bump (4.5 s)."""
    s = ["simulation.duration=4.5"]
    return {
        "held": (build(tmp, SEDAN, "sedan", set_=s + TIGHT), native(tmp, SEDAN, "sedan", s + TIGHT)),
        "loose": (build(tmp, SEDAN, "sedan-loose", set_=s), native(tmp, SEDAN, "sedan-loose", s)),
    }


def test_fmpy_validates_the_plant_and_controller_fmus(tmp):
    fmus = [
        build(tmp, FULL, "full"),
        build(tmp, SEDAN, "sedan-v"),
        build(tmp, MCPHERSON, "mcpherson"),
        build(tmp, SEDAN, "fuzzy-controller", kind="controller", set_=[FUZZY]),
    ]
    for f in fmus:
        assert validate_fmu(str(f)) == [], f
    md = read_model_description(str(fmus[3]))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    # The clipped-optimal fuzzy law reads each corner's travel, velocities, body
    # acceleration, damper force (and MR states); it drives the four coil currents.
    assert "fl.travel_vel" in inputs and "rr.damper_force" in inputs
    assert outputs == ["fl.command", "fr.command", "rl.command", "rr.command"]
    assert md.coSimulation.canInterpolateInputs is False
    assert read_model_description(str(fmus[0])).coSimulation.canInterpolateInputs is True


def constant_commands(stop, value=1.0):
    names = [f"input.{c}.command" for c in ("fl", "fr", "rl", "rr")]
    rows = [(0.0, *[value] * 4), (stop, *[value] * 4)]
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def test_plant_fmu_on_its_own_road_reproduces_the_native_run(tmp, sedan_cases):
    full_set = ["simulation.duration=3.0", *TIGHT]
    fmu = build(tmp, FULL, "full-tight", set_=full_set)
    ref = native(tmp, FULL, "full-tight", full_set)
    r = simulate_fmu(
        str(fmu), stop_time=3.0, step_size=STEP, output_interval=STEP,
        start_values={"road.embedded": True}, output=channels(fmu),
    )
    rel, c = worst(r, ref, channels(fmu))
    print(f"linear full car, own road: worst {c} at {rel:.2e} of its peak")
    assert rel < 1e-6, (c, rel)
    fmu, ref = sedan_cases["held"]
    r = simulate_fmu(
        str(fmu), stop_time=4.5, step_size=STEP, output_interval=STEP,
        start_values={"road.embedded": True}, input=constant_commands(4.5),
        output=channels(fmu),
    )
    rel, c = worst(r, ref, channels(fmu))
    print(f"MR sedan, own road: worst {c} at {rel:.2e} of its peak")
    assert rel < 1e-6, (c, rel)


def recorded_road(ref):
    cols = {"time": ref["t"].to_numpy()}
    for c in ("fl", "fr", "rl", "rr"):
        cols[f"input.{c}.road"] = ref[f"{c}.road"].to_numpy()
        cols[f"input.{c}.road_rate"] = ref[f"{c}.road_rate"].to_numpy()
        cols[f"input.{c}.command"] = ref[f"{c}.command"].to_numpy()
    return np.array(list(zip(*cols.values())), dtype=[(k, float) for k in cols])


def test_plant_fmu_fed_the_recorded_road_at_1_ms(tmp, sedan_cases):
    fmu, ref = sedan_cases["loose"]
    names = channels(fmu)
    # FMPy's own master records the outputs after each step, before it sets the next
    # inputs: the direct feedthrough channels (road, road_rate, tire_force) then show
    # the held inputs. Run it to check that it works; compare the master below, which
    # reads the outputs at each point after setting its inputs, as the native run does.
    r = simulate_fmu(
        str(fmu), stop_time=4.5, step_size=STEP, output_interval=STEP,
        input=recorded_road(ref), output=names,
    )
    assert len(r) == len(ref) and np.all(np.isfinite(r["body.heave_acc"]))
    rel_held, c_held = worst(fed(fmu, tmp, ref, names, derivatives=False), ref, names)
    rel, c = worst(fed(fmu, tmp, ref, names, derivatives=True), ref, names)
    print(
        f"MR sedan fed the recorded road at 1 ms: held {rel_held:.2e} ({c_held}), "
        f"with input derivatives {rel:.2e} ({c})"
    )
    assert rel_held < 1e-2, (c_held, rel_held)
    assert rel < 1e-3, (c, rel)


def fed(fmu, tmp, ref, names, derivatives):
    """A master that feeds the recorded road and commands at each communication point
    and reads the outputs there; with `derivatives`, also the slopes to the next point
    by fmi2SetRealInputDerivatives, so that the FMU follows the recorded signals
    linearly between points (FMPy's own set_input_derivatives fails with several
    inputs in 0.3.32)."""
    md, s = slave(fmu, tmp, f"fed-{derivatives}")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    road = [n for n in vr if n.startswith("input.") and (n.endswith(".road") or n.endswith(".road_rate"))]
    commands = [n for n in vr if n.startswith("input.") and n.endswith(".command")]
    series = {n: ref[n[len("input."):]].to_numpy() for n in road + commands}
    out_vr = [vr[n] for n in names]
    s.instantiate()
    s.setupExperiment(startTime=0.0, stopTime=float(ref["t"].iloc[-1]))
    s.enterInitializationMode()
    s.exitInitializationMode()
    rows = []
    n = len(ref)
    for k in range(n):
        s.setReal([vr[x] for x in road + commands], [series[x][k] for x in road + commands])
        if derivatives and k + 1 < n:
            slopes = [(series[x][k + 1] - series[x][k]) / STEP for x in road]
            s.setRealInputDerivatives([vr[x] for x in road], [1] * len(road), slopes)
        rows.append(s.getReal(out_vr))
        if k + 1 < n:
            s.doStep(k * STEP, STEP)
    s.terminate()
    s.freeInstance()
    rows = np.array(rows)
    return {name: rows[:, j] for j, name in enumerate(names)}


def slave(fmu, tmp, name):
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu), unzipdir=str(tmp / f"unzipped-{name}"))
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    return md, s


def test_study_001_as_co_simulation_matches_the_native_closed_loop(tmp):
    dur = 4.5
    s = [f"simulation.duration={dur}", FUZZY]
    plant_fmu = build(tmp, SEDAN, "cosim-plant", set_=s)
    ctrl_fmu = build(tmp, SEDAN, "cosim-controller", kind="controller", set_=s)
    ref = native(tmp, SEDAN, "cosim", s)
    pmd, plant = slave(plant_fmu, tmp, "plant")
    cmd, ctrl = slave(ctrl_fmu, tmp, "controller")
    pvr = {v.name: v.valueReference for v in pmd.modelVariables}
    cin = [(v.valueReference, pvr[v.name]) for v in cmd.modelVariables if v.causality == "input"]
    cout = [
        (v.valueReference, pvr[f"input.{v.name}"])
        for v in cmd.modelVariables
        if v.causality == "output"
    ]
    for u in (plant, ctrl):
        u.instantiate()
        u.setupExperiment(startTime=0.0, stopTime=dur)
    plant.setBoolean([pvr["road.embedded"]], [True])
    for u in (plant, ctrl):
        u.enterInitializationMode()
        u.exitInitializationMode()
    ctrl_in = [c for c, _ in cin]
    plant_out = [p for _, p in cin]
    heave_vel = []
    n = round(dur / STEP)
    for k in range(n + 1):
        t = k * STEP
        # Gauss-Seidel: the controller samples y(t_k) first, the plant then holds
        # its command over [t_k, t_k + h], as in the native closed loop.
        ctrl.setReal(ctrl_in, plant.getReal(plant_out))
        ctrl.doStep(t, STEP)
        plant.setReal([p for _, p in cout], ctrl.getReal([c for c, _ in cout]))
        # Read after the commands of t_k are set, as a native run records.
        heave_vel.append(plant.getReal([pvr["body.heave_vel"]])[0])
        if k == n:
            break
        plant.doStep(t, STEP)
    for u in (plant, ctrl):
        u.terminate()
        u.freeInstance()
    got = np.sqrt(np.mean(np.square(heave_vel)))
    want = np.sqrt(np.mean(np.square(ref["body.heave_vel"].to_numpy())))
    print(f"study 001 co-simulation: body heave velocity r.m.s. {got:.6g} vs native {want:.6g} m/s ({got / want - 1:+.2e})")
    assert abs(got / want - 1) < 0.01


def test_broken_sequences_get_fmi2error_and_a_log_line(tmp):
    fmu = build(tmp, SEDAN, "broken", set_=["simulation.duration=1.0"])
    md, s = slave(fmu, tmp, "broken")
    lines = []

    # FMPy's logger callback type; the message arrives through our "%s" format.
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE, fmi2CallbackFunctions, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2StepFinishedTYPE
    from fmpy import calloc, free

    def logger(env, name, status, category, message):
        lines.append((status, category.decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.stepFinished = fmi2StepFinishedTYPE()
    cb.componentEnvironment = None
    s.instantiate(callbacks=cb)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with pytest.raises(FMICallException):
        s.doStep(0.0, STEP)  # before initialisation
    assert any("fmi2DoStep" in m and "step mode" in m for _, _, m in lines), lines
    s.setupExperiment(startTime=0.0, stopTime=1.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    n = len(lines)
    with pytest.raises(FMICallException):
        s.getReal([100000])  # no such value reference
    assert "100000" in lines[n][2] and lines[n][0] == 3, lines[n:]
    with pytest.raises(FMICallException):
        s.setReal([vr["input.fl.road"]], [float("nan")])
    assert "input.fl.road" in lines[-1][2] and "finite" in lines[-1][2], lines[-1]
    with pytest.raises(FMICallException):
        s.setReal([vr["vehicle.body.mass"]], [1.0])  # a parameter after initialisation
    # After the errors the instance still steps.
    s.doStep(0.0, STEP)
    s.terminate()
    s.freeInstance()
    # A wrong GUID: fmi2Instantiate returns NULL with the reason logged.
    lines.clear()
    bad = FMU2Slave(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=str(tmp / "unzipped-broken"),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="bad",
    )
    with pytest.raises(Exception):
        bad.instantiate(callbacks=cb)
    assert any("GUID" in m for _, _, m in lines), lines
    # A null component and null arrays are refused without touching memory.
    lib = ctypes.CDLL(str(next((tmp / "unzipped-broken" / "binaries" / "linux64").glob("*.so"))))
    lib.fmi2DoStep.restype = ctypes.c_int
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    assert lib.fmi2DoStep(None, 0.0, 0.001, 0) == 3
