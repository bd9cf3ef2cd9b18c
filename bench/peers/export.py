#!/usr/bin/env python3
"""Exports ridelab's own models and recorded roads for the peer tools (bench/peers).

    python3 export.py --ridelab PATH --work DIR

writes into DIR (a scratch directory, nothing under the repository):

full/                     linear full car on the class D two-track road (full-random.toml)
  linear.json             `ridelab linear --json` (A, B, states, inputs)
  model.json              A, B and the C, D of every output channel of ridelab (57), built
                          from docs/outputs.md "Channels" and checked against ridelab's own
                          timeseries.csv by peers.py
  model.txt               A, B as text for linear_rk4.c
  road.txt, road.f64      the recorded road: heights and rates under the four wheels at
                          10 kHz (ridelab `run` with [output] limited to *.road, *.road_rate)
  road_1k.npy             the same road at the 1 kHz output grid (every 10th sample)
  ref/                    ridelab DOPRI5 at rtol 1e-10, atol 1e-13, all channels at 1 kHz
mr-study001/, mr-spencer/ the MR sedan (sedan-mr.toml) with the study 001 dampers, and the
                          Spencer variant of crates/ridelab/benches/runs.rs
  scenario.toml           the scenario as run (presets expanded, overrides applied)
  params.json, params.txt every number the hand-written model needs (params.txt for C)
  road.txt, road.f64      recorded road at 10 kHz, as above
  ref/                    ridelab at rtol 1e-10, atol 1e-13 (the verification reference)
"""
import argparse
import json
import os
import subprocess
import sys
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
FULL = os.path.join(REPO, "studies/model-comparison/full-random.toml")
SEDAN = os.path.join(REPO, "studies/fullcar-mr-fuzzy/sedan-mr.toml")
# crates/ridelab/benches/runs.rs, `sedan_spencer_*`
SPENCER_SET = [
    'vehicle.corner_defaults.damper={preset="spencer1997", force_scale=0.555}',
    "control.command=1.125",
]
ROAD_RATE = 10000.0  # Hz: the recorded road's sample rate
TIGHT = ["simulation.rtol=1e-10", "simulation.atol=1e-13"]
CORNERS = ["fl", "fr", "rl", "rr"]


def ridelab_run(ridelab, scenario, out, sets=(), fmt="csv"):
    cmd = [ridelab, "run", scenario, "--out", out, "--force", "--format", fmt]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"ridelab failed: {' '.join(cmd)}\n{p.stderr}")
    with open(os.path.join(out, "metrics.json")) as f:
        return json.load(f)


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return header, data


def record_road(ridelab, scenario, out, sets=()):
    """The road under every wheel at ROAD_RATE, as ridelab's channels <c>.road and
    <c>.road_rate (the vehicle's integration does not change them)."""
    ridelab_run(
        ridelab,
        scenario,
        out,
        list(sets)
        + [
            f"simulation.output_rate={ROAD_RATE}",
            'output={channels=["*.road", "*.road_rate"]}',
        ],
    )
    header, data = read_csv(os.path.join(out, "timeseries.csv"))
    cols = [header.index(f"{c}.road") for c in CORNERS] + [
        header.index(f"{c}.road_rate") for c in CORNERS
    ]
    return data[:, 0], np.ascontiguousarray(data[:, cols])


def write_road(d, t, road):
    dt = 1.0 / ROAD_RATE
    assert np.allclose(t, np.arange(len(t)) * dt, rtol=0, atol=1e-12)
    with open(os.path.join(d, "road.txt"), "w") as f:
        f.write(f"{len(CORNERS)} {len(t)} {dt!r}\n")
    road.astype("<f8").tofile(os.path.join(d, "road.f64"))
    np.save(os.path.join(d, "road.npy"), road)


def vehicle_of(scn):
    """Corner positions, masses and elements of the scenario as run (corner_defaults
    merged under each corner, docs/scenarios.md)."""
    v = scn["vehicle"]
    geo = v.get("geometry", {})
    a, b = geo["a"], geo["b"]
    tf = geo.get("track_front", geo.get("track"))
    tr = geo.get("track_rear", geo.get("track"))
    pos = {"fl": (a, tf / 2), "fr": (a, -tf / 2), "rl": (-b, tr / 2), "rr": (-b, -tr / 2)}

    def merge(lo, hi):
        out = dict(lo)
        for k, val in hi.items():
            if isinstance(val, dict) and isinstance(out.get(k), dict):
                out[k] = merge(out[k], val)
            else:
                out[k] = val
        return out

    corners = []
    for c in CORNERS:
        cc = merge(v.get("corner_defaults", {}), v.get("corners", {}).get(c, {}))
        x, y = pos[c]
        corners.append(
            dict(
                id=c,
                x=x,
                y=y,
                mu=cc["unsprung_mass"],
                k=cc.get("spring", {}).get("stiffness", 0.0),
                kt=cc["tire"]["stiffness"],
                ct=cc["tire"].get("damping", 0.0),
                lift_off=cc["tire"].get("lift_off", False),
                damper=cc.get("damper"),
            )
        )
    bars = []
    arb = v.get("anti_roll_bar", {})
    if "front" in arb:
        bars.append((0, 1, arb["front"]))
    if "rear" in arb:
        bars.append((2, 3, arb["rear"]))
    body = v["body"]
    return dict(
        mass=body["mass"],
        pitch_inertia=body["pitch_inertia"],
        roll_inertia=body["roll_inertia"],
        gravity=v.get("gravity", 9.80665),
        corners=corners,
        bars=bars,
    )


def static_loads(veh):
    """W_i = -k_t q_u,i from K q = f_g (docs/models.md §4): springs, bars and tyres."""
    n = 7
    K = np.zeros((n, n))
    g = []
    for i, c in enumerate(veh["corners"]):
        gi = np.zeros(n)
        gi[0], gi[1], gi[2], gi[3 + i] = 1.0, c["x"], c["y"], -1.0
        g.append(gi)
        K += c["k"] * np.outer(gi, gi)
        K[3 + i, 3 + i] += c["kt"]
    for l, r, k in veh["bars"]:
        d = g[l] - g[r]
        K += k * np.outer(d, d)
    grav = veh["gravity"]
    fg = -grav * np.array([veh["mass"], 0, 0] + [c["mu"] for c in veh["corners"]])
    q = np.linalg.solve(K, fg)
    return [-c["kt"] * q[3 + i] for i, c in enumerate(veh["corners"])]


def linear_outputs(lin, veh, channels):
    """C, D of ridelab's channels (docs/outputs.md "Channels") for x' = A x + B u with
    u = [road heights of fl fr rl rr, road rates of fl fr rl rr]."""
    A, B = np.array(lin["A"]), np.array(lin["B"])
    st, inp = lin["states"], lin["inputs"]
    n, m = A.shape[0], B.shape[1]
    S = {s: i for i, s in enumerate(st)}
    U = {s: i for i, s in enumerate(inp)}

    def sel(i):
        r = np.zeros(n)
        r[i] = 1.0
        return r, np.zeros(m)

    def comb(*terms):
        c, d = np.zeros(n), np.zeros(m)
        for w, (ci, di) in terms:
            c += w * ci
            d += w * di
        return c, d

    rows = {}
    for j, ax in enumerate(["heave", "pitch", "roll"]):
        rows[f"body.{ax}"] = sel(S[f"body.{ax}"])
        rows[f"body.{ax}_vel"] = sel(S[f"body.{ax}_vel"])
        k = S[f"body.{ax}_vel"]
        rows[f"body.{ax}_acc"] = (A[k].copy(), B[k].copy())
    for i, c in enumerate(veh["corners"]):
        cid, x, y = c["id"], c["x"], c["y"]
        ur = np.zeros(m)
        ur[U[f"{cid}.road"]] = 1.0
        ud = np.zeros(m)
        ud[U[f"{cid}.road_rate"]] = 1.0
        road, rate = (np.zeros(n), ur), (np.zeros(n), ud)
        wheel, wheel_v = sel(S[f"{cid}.wheel"]), sel(S[f"{cid}.wheel_vel"])
        body = comb((1, rows["body.heave"]), (x, rows["body.pitch"]), (y, rows["body.roll"]))
        body_v = comb(
            (1, rows["body.heave_vel"]), (x, rows["body.pitch_vel"]), (y, rows["body.roll_vel"])
        )
        body_a = comb(
            (1, rows["body.heave_acc"]), (x, rows["body.pitch_acc"]), (y, rows["body.roll_acc"])
        )
        travel = comb((1, body), (-1, wheel))
        travel_v = comb((1, body_v), (-1, wheel_v))
        rows.update(
            {
                f"{cid}.road": road,
                f"{cid}.road_rate": rate,
                f"{cid}.wheel": wheel,
                f"{cid}.wheel_vel": wheel_v,
                f"{cid}.body": body,
                f"{cid}.body_vel": body_v,
                f"{cid}.body_acc": body_a,
                f"{cid}.travel": travel,
                f"{cid}.travel_vel": travel_v,
                f"{cid}.spring_force": comb((-c["k"], travel)),
                f"{cid}.damper_force": comb((-c["damper"]["coefficient"], travel_v)),
                f"{cid}.tire_force": comb(
                    (c["kt"], road), (-c["kt"], wheel), (c["ct"], rate), (-c["ct"], wheel_v)
                ),
            }
        )
    C = np.array([rows[ch][0] for ch in channels])
    D = np.array([rows[ch][1] for ch in channels])
    return C, D


def export_full(ridelab, work):
    d = os.path.join(work, "full")
    os.makedirs(d, exist_ok=True)
    p = subprocess.run([ridelab, "linear", FULL, "--json"], capture_output=True, text=True, check=True)
    lin = json.loads(p.stdout)
    with open(os.path.join(d, "linear.json"), "w") as f:
        json.dump(lin, f)
    ref = os.path.join(d, "ref")
    m = ridelab_run(ridelab, FULL, ref, TIGHT)
    with open(os.path.join(ref, "scenario.toml"), "rb") as f:
        scn = tomllib.load(f)
    veh = vehicle_of(scn)
    with open(os.path.join(ref, "channels.json")) as f:
        channels = [c["name"] for c in json.load(f)][1:]
    expected_inputs = [f"{c}.road" for c in CORNERS] + [f"{c}.road_rate" for c in CORNERS]
    assert lin["inputs"] == expected_inputs, lin["inputs"]
    C, D = linear_outputs(lin, veh, channels)
    states_channels = lin["states"]  # every state is also a channel of the same name
    t, road = record_road(ridelab, FULL, os.path.join(d, "road-run"))
    write_road(d, t, road)
    step = int(round(ROAD_RATE / scn["simulation"].get("output_rate", 1000.0)))
    np.save(os.path.join(d, "road_1k.npy"), road[::step])
    model = dict(
        A=lin["A"],
        B=lin["B"],
        C=C.tolist(),
        D=D.tolist(),
        states=lin["states"],
        inputs=lin["inputs"],
        outputs=channels,
        state_channels=states_channels,
        duration=scn["simulation"]["duration"],
        output_rate=scn["simulation"].get("output_rate", 1000.0),
        speed=scn["road"]["speed"],
        ref_run=m["run"],
    )
    with open(os.path.join(d, "model.json"), "w") as f:
        json.dump(model, f)
    A, B = np.array(lin["A"]), np.array(lin["B"])
    with open(os.path.join(d, "model.txt"), "w") as f:
        f.write(f"{A.shape[0]} {B.shape[1]}\n")
        for row in A:
            f.write(" ".join(repr(float(v)) for v in row) + "\n")
        for row in B:
            f.write(" ".join(repr(float(v)) for v in row) + "\n")


def breakpoint_times(scn, veh):
    """Road breakpoints under the front and rear wheels (docs/models.md §5): the ends of
    the ISO 8608 fade-in window and of the bump, at t = (s + lag) / V."""
    road = scn["road"]
    V = road["speed"]
    start = road.get("start", 0.0)
    parts = road["profile"]
    parts = parts if isinstance(parts, list) else [parts]
    s_list = []
    for p in parts:
        if p["type"] == "iso8608":
            fade = p.get("fade_in", 10.0)
            s_list += [start, start + fade] if fade > 0 else []
        elif p["type"] == "bump":
            s_list += [p["start"], p["start"] + p["length"]]
        else:
            raise SystemExit(f"road part {p['type']} is not handled by the peers")
    x_front = max(c["x"] for c in veh["corners"])
    lags = sorted({x_front - c["x"] for c in veh["corners"]})
    dur = scn["simulation"]["duration"]
    ts = sorted({(s + lag - start) / V for s in s_list for lag in lags})
    return [t for t in ts if 0.0 < t < dur]


def export_mr(ridelab, work, name, sets):
    d = os.path.join(work, name)
    os.makedirs(d, exist_ok=True)
    ref = os.path.join(d, "ref")
    m = ridelab_run(ridelab, SEDAN, ref, list(sets) + TIGHT)
    with open(os.path.join(ref, "scenario.toml"), "rb") as f:
        scn = tomllib.load(f)
    veh = vehicle_of(scn)
    W = static_loads(veh)
    # Cross-check the static loads against metrics.json: rel_rms = rms / W.
    for i, c in enumerate(CORNERS):
        w_m = m["metrics"][f"{c}.tire_force.rms"] / m["metrics"][f"{c}.tire_force.rel_rms"]
        assert abs(w_m - W[i]) < 1e-9 * W[i], (c, w_m, W[i])
    dmp = veh["corners"][0]["damper"]
    assert all(c["damper"] == dmp for c in veh["corners"]), "one damper at every corner"
    assert dmp["type"] == "mr-spencer"
    s = dmp.get("force_scale", 1.0)
    aff = lambda k: (s * dmp[k]["a"], s * dmp[k].get("b", 0.0))
    ctl = scn["control"]
    assert ctl["type"] == "constant", ctl
    # The run settings of the scenario itself (scn is the tight-tolerance reference run).
    with open(SEDAN, "rb") as f:
        sim = tomllib.load(f)["simulation"]
    brk = breakpoint_times(scn, veh)
    params = dict(
        body=[veh["mass"], veh["pitch_inertia"], veh["roll_inertia"]],
        corners=[[c["x"], c["y"], c["mu"], c["k"], c["kt"], c["ct"], W[i]] for i, c in enumerate(veh["corners"])],
        lift_off=all(c["lift_off"] for c in veh["corners"]),
        bars=veh["bars"],
        spencer=[*aff("c0"), *aff("c1"), *aff("alpha"), s * dmp["k0"], s * dmp["k1"],
                 dmp["gamma"], dmp["beta"], dmp["a"], dmp["n"], dmp["eta"],
                 dmp["command_min"], dmp["command_max"], float(ctl["command"])],
        run=[ctl["sample_time"], sim["duration"], sim.get("output_rate", 1000.0),
             sim.get("rtol", 1e-6), sim.get("atol", 1e-9), sim.get("max_step", 0.1)],
        breakpoints=brk,
        speed=scn["road"]["speed"],
        ref_run=m["run"],
    )
    assert params["lift_off"] or not any(c["lift_off"] for c in veh["corners"])
    with open(os.path.join(d, "params.json"), "w") as f:
        json.dump(params, f, indent=1)
    r = lambda v: repr(float(v))
    with open(os.path.join(d, "params.txt"), "w") as f:
        f.write("body " + " ".join(map(r, params["body"])) + "\n")
        for c in params["corners"]:
            f.write("corner " + " ".join(map(r, c)) + "\n")
        f.write(f"lift_off {int(params['lift_off'])}\n")
        f.write(f"bars {len(params['bars'])}\n")
        for l, rr, k in params["bars"]:
            f.write(f"bar {l} {rr} {r(k)}\n")
        f.write("spencer " + " ".join(map(r, params["spencer"])) + "\n")
        f.write("run " + " ".join(map(r, params["run"])) + "\n")
        f.write(f"breakpoints {len(brk)}\nt " + " ".join(map(r, brk)) + "\n")
    t, road = record_road(ridelab, SEDAN, os.path.join(d, "road-run"), sets)
    write_road(d, t, road)
    with open(os.path.join(d, "sets.json"), "w") as f:
        json.dump(list(sets), f)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ridelab", default=os.path.join(REPO, "target/release/ridelab"))
    ap.add_argument("--work", default=os.path.expanduser("~/tmp/ridelab-peers"))
    a = ap.parse_args(argv)
    export(a.ridelab, a.work)


def export(ridelab, work):
    os.makedirs(work, exist_ok=True)
    export_full(ridelab, work)
    export_mr(ridelab, work, "mr-study001", [])
    export_mr(ridelab, work, "mr-spencer", SPENCER_SET)
    print(f"exported to {work}", file=sys.stderr)


if __name__ == "__main__":
    main()
