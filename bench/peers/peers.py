#!/usr/bin/env python3
"""ridelab against independent peer tools on ridelab's own exported models and recorded
roads, measured side by side in one run (bench/peers/README.md).

    /tmp/peers-venv/bin/python bench/peers/peers.py [--ridelab PATH] [--work DIR] [--quick]

Steps: export the models and roads from ridelab (export.py) unless --no-export and they
exist; compile the C peers; verify every peer against ridelab (max deviations printed);
time everything round-robin (one run of every tool per round, so a load change on the
machine hits all of them alike); print the ratio table as markdown and write
DIR/results.json.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the repository
sys.path.insert(0, HERE)
import export as ex  # noqa: E402

CORNERS = ex.CORNERS


# --------------------------------------------------------------------------------------
# helpers


def sh(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stdout}\n{p.stderr}")
    return p.stdout


def ridelab_time(ridelab, scenario, out, sets):
    """One CLI run; its metrics.json run block (wall_time_s = simulation and online
    metrics, not the file writing, not the process start or scenario/road set-up)."""
    m = ex.ridelab_run(ridelab, scenario, out, sets, fmt="parquet")
    return m["run"]


class Road:
    """The recorded road of export.py read by cubic Hermite interpolation in time, as
    road.h does for the C peers."""

    def __init__(self, d):
        with open(os.path.join(d, "road.txt")) as f:
            nw, n, dt = f.read().split()
        self.nw, self.n, self.dt = int(nw), int(n), float(dt)
        r = np.load(os.path.join(d, "road.npy"))
        self.z, self.v = r[:, : self.nw].copy(), r[:, self.nw :].copy()

    def __call__(self, t):
        s = t / self.dt
        k = min(max(int(s), 0), self.n - 2)
        th = s - k
        dt = self.dt
        th2, om = th * th, 1.0 - th
        z0, z1, r0, r1 = self.z[k], self.z[k + 1], self.v[k], self.v[k + 1]
        h = (1 + 2 * th) * om * om * z0 + th * om * om * dt * r0 + th2 * (3 - 2 * th) * z1 + th2 * (th - 1) * dt * r1
        d00 = 6 * th2 - 6 * th
        v = d00 * (z0 - z1) / dt + (3 * th2 - 4 * th + 1) * r0 + (3 * th2 - 2 * th) * r1
        return h, v

    def many(self, ts):
        """Heights and rates at many times at once: two (nw, len(ts)) arrays."""
        s = np.asarray(ts) / self.dt
        k = np.clip(s.astype(np.int64), 0, self.n - 2)
        th = (s - k)[None, :]
        dt = self.dt
        th2, om = th * th, 1.0 - th
        z0, z1, r0, r1 = self.z[k].T, self.z[k + 1].T, self.v[k].T, self.v[k + 1].T
        h = (1 + 2 * th) * om * om * z0 + th * om * om * dt * r0 + th2 * (3 - 2 * th) * z1 + th2 * (th - 1) * dt * r1
        v = (6 * th2 - 6 * th) * (z0 - z1) / dt + (3 * th2 - 4 * th + 1) * r0 + (3 * th2 - 2 * th) * r1
        return h, v


def rel_dev(a, b):
    """max |a - b| / max |b| (b the reference)."""
    scale = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / scale) if scale > 0 else float(np.max(np.abs(a - b)))


def timeseries(d):
    header, data = ex.read_csv(os.path.join(d, "timeseries.csv"))
    return {h: data[:, i] for i, h in enumerate(header)}


# --------------------------------------------------------------------------------------
# the linear full car in Python


class Linear:
    def __init__(self, work):
        d = os.path.join(work, "full")
        with open(os.path.join(d, "model.json")) as f:
            m = json.load(f)
        self.m = m
        self.A, self.B = np.array(m["A"]), np.array(m["B"])
        self.C, self.D = np.array(m["C"]), np.array(m["D"])
        self.road = Road(d)
        self.u1k = np.load(os.path.join(d, "road_1k.npy"))  # (10001, 8)
        n = int(round(m["duration"] * m["output_rate"])) + 1
        self.T = np.arange(n) / m["output_rate"]
        self.d = d

    def rhs(self, t, x):
        h, v = self.road(t)
        return self.A @ x + self.B @ np.concatenate((h, v))

    def solve_ivp(self, method, rtol, atol):
        """SciPy solve_ivp of x' = A x + B u(t), outputs every channel (C x + D u) at the
        1 kHz output grid. Returns (Y, sol)."""
        from scipy.integrate import solve_ivp

        sol = solve_ivp(self.rhs, (0.0, self.T[-1]), np.zeros(self.A.shape[0]), method=method,
                        t_eval=self.T, rtol=rtol, atol=atol)
        Y = self.C @ sol.y + self.D @ self.u1k.T
        return Y, sol

    def sys(self):
        import control

        return control.ss(self.A, self.B, self.C, self.D)

    def forced_response(self, sys):
        import control

        r = control.forced_response(sys, self.T, self.u1k.T, 0.0)
        return np.asarray(r.outputs)


# --------------------------------------------------------------------------------------
# the MR sedan in Python (vectorised NumPy right-hand side)


class MrSedan:
    NQ, NX = 7, 26

    def __init__(self, work, name):
        d = os.path.join(work, name)
        with open(os.path.join(d, "params.json")) as f:
            p = json.load(f)
        self.p, self.d = p, d
        c = np.array(p["corners"])
        self.cx, self.cy, self.mu, self.ks, self.kt, self.ct, self.W = c.T
        (self.c0a, self.c0b, self.c1a, self.c1b, self.ala, self.alb, self.k0, self.k1, self.gam,
         self.bet, self.aa, n, self.eta, self.cmin, self.cmax, self.cmd) = p["spencer"]
        assert n == 2.0
        self.M, self.Ip, self.Ir = p["body"]
        self.lift = p["lift_off"]
        self.bars = p["bars"]
        self.ts, self.dur, self.rate, self.rtol, self.atol, self.max_step = p["run"]
        self.road = Road(d)
        n_out = int(np.floor(self.dur * self.rate + 1e-9)) + 1
        self.T = np.arange(n_out) / self.rate
        self.x0 = np.zeros(self.NX)
        self.x0[2 * self.NQ + 2 :: 3] = self.cmin

    def rhs(self, t, x):
        """f(t, x) for x of shape (26,) or (26, k) (solve_ivp's vectorized=True)."""
        zr, vr = self.road(t)
        return self.f(x.reshape(self.NX, -1), zr[:, None], vr[:, None]).reshape(x.shape)

    def f(self, X, zr, vr):
        """f for states X (26, k) and road heights / rates zr, vr (4, 1) or (4, k). Written
        with as few NumPy operations as possible (matrix forms of the corner geometry and
        the anti-roll bars), since each costs about a microsecond on such small arrays."""
        if not hasattr(self, "_P"):
            self._P = np.column_stack((np.ones(4), self.cx, self.cy))  # body point of each corner
            self._G = np.row_stack((np.ones(4), self.cx, self.cy)) / np.array([[self.M], [self.Ip], [self.Ir]])
            Bm = np.zeros((4, 4))
            for l, r, k in self.bars:
                l, r = int(l), int(r)
                Bm[l, l] -= k; Bm[l, r] += k; Bm[r, l] += k; Bm[r, r] -= k
            self._Ks = (Bm - np.diag(self.ks + self.k1))  # spring, k1 and bars: f = Ks d - c1 yd
            self._kt, self._ct = self.kt[:, None], self.ct[:, None]
            self._W = self.W[:, None]
            self._imu = 1.0 / self.mu[:, None]
            self._vc = min(max(self.cmd, self.cmin), self.cmax)
        q, qd = X[: self.NQ], X[self.NQ : 2 * self.NQ]
        z, y, u = X[14:26:3], X[15:26:3], X[16:26:3]
        d = self._P @ q[:3] - q[3:7]
        dd = self._P @ qd[:3] - qd[3:7]
        c0 = self.c0a + self.c0b * u
        c1 = self.c1a + self.c1b * u
        yd = ((self.ala + self.alb * u) * z + c0 * dd + self.k0 * (d - y)) / (c0 + c1)
        w = dd - yd
        zd = -self.gam * np.abs(w) * z * np.abs(z) - self.bet * w * z * z + self.aa * w
        f = self._Ks @ d - c1 * yd
        dyn = self._kt * (zr - q[3:7]) + self._ct * (vr - qd[3:7])
        tire = np.maximum(dyn, -self._W) if self.lift else dyn
        out = np.empty_like(X)
        out[: self.NQ] = qd
        out[self.NQ : self.NQ + 3] = self._G @ f
        out[self.NQ + 3 : 2 * self.NQ] = (tire - f) * self._imu
        out[14:26:3] = zd
        out[15:26:3] = yd
        out[16:26:3] = self.eta * (self._vc - u)
        return out

    def solve_ivp(self, method, rtol=None, atol=None):
        """One solve_ivp call over the whole run (the constant command needs no sampling:
        see the README), states at the 1 kHz output grid, then the body heave
        acceleration at every output sample (f evaluated on all samples at once)."""
        from scipy.integrate import solve_ivp

        sol = solve_ivp(self.rhs, (0.0, self.T[-1]), self.x0, method=method, t_eval=self.T,
                        rtol=rtol or self.rtol, atol=atol or self.atol, vectorized=True,
                        max_step=self.max_step)
        zr, vr = self.road.many(sol.t)
        acc = self.f(sol.y, zr, vr)[self.NQ]
        return sol, acc


# --------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ridelab", default=os.path.join(ex.REPO, "target/release/ridelab"))
    ap.add_argument("--work", default=os.path.expanduser("~/tmp/ridelab-peers"))
    ap.add_argument("--quick", action="store_true", help="3 rounds instead of 7, 1 of the slow SciPy MR runs")
    ap.add_argument("--rounds", type=int, default=None)
    ap.add_argument("--no-export", action="store_true", help="reuse an existing export in --work")
    ap.add_argument("--cflags", default="-O3", help="C compiler flags (default: -O3)")
    ap.add_argument("--table", metavar="RESULTS_JSON", help="only print the table of an earlier results.json")
    a = ap.parse_args()
    if a.table:
        with open(a.table) as f:
            print(make_table(json.load(f)))
        return
    ridelab = os.path.abspath(a.ridelab)
    work = os.path.abspath(a.work)
    rounds = a.rounds or (3 if a.quick else 7)
    slow_rounds = 1 if a.quick else 5  # SciPy on the MR sedan (seconds per run)

    if not (a.no_export and os.path.exists(os.path.join(work, "mr-spencer", "params.txt"))):
        ex.export(ridelab, work)
    bindir = os.path.join(work, "bin")
    os.makedirs(bindir, exist_ok=True)
    cc = os.environ.get("CC", "cc")
    for src in ["linear_rk4", "mr_dopri5"]:
        sh([cc, *a.cflags.split(), "-o", os.path.join(bindir, src), os.path.join(HERE, src + ".c"), "-lm"])
    cc_version = sh([cc, "--version"]).splitlines()[0]

    import scipy
    import control

    full = ex.FULL
    fd = os.path.join(work, "full")
    lin = Linear(work)
    states = lin.m["states"]
    rk4_sets = [
        'simulation.integrator="rk4"',
        "simulation.step=1e-3",
        # The states written and only their metrics: no model evaluation per sample.
        "output={channels=[" + ", ".join(f'"{s}"' for s in states) + '], metrics="selected"}',
    ]
    ver = {}

    # ---------------- verification: linear full car ----------------
    print("## Verification\n", file=sys.stderr)
    ref = timeseries(os.path.join(fd, "ref"))
    X = np.array([ref[s] for s in states])
    U = np.array([ref[s] for s in lin.m["inputs"]])
    Y = np.array([ref[c] for c in lin.m["outputs"]])
    Yp = lin.C @ X + lin.D @ U
    ver["full: C, D against ridelab's channels (ridelab's own states and road)"] = max(
        rel_dev(Yp[i], Y[i]) for i in range(len(Y)))
    U10 = np.concatenate((lin.road.z[::10], lin.road.v[::10]), 1).T
    ver["full: recorded 10 kHz road at the 1 kHz samples against ridelab's road channels"] = max(
        rel_dev(U10[i], U[i]) for i in range(U.shape[0]))
    t0 = time.perf_counter()
    Ytight, _ = lin.solve_ivp("DOP853", 1e-9, 1e-12)
    ver["full: exported A, B, C, D + recorded road in SciPy DOP853 rtol 1e-9 against ridelab rtol 1e-10 (worst of 57 channels)"] = max(
        rel_dev(Ytight[i], Y[i]) for i in range(len(Y)))
    print(f"  (DOP853 reference took {time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    sysc = lin.sys()
    Yfr = lin.forced_response(sysc)
    ver["full: python-control forced_response (1 kHz road, linear between samples) against ridelab rtol 1e-10 (worst channel)"] = max(
        rel_dev(Yfr[i], Y[i]) for i in range(len(Y)))
    ch = lin.m["outputs"]
    ih = ch.index("body.heave_acc")
    ver["full: forced_response body.heave_acc against ridelab rtol 1e-10"] = rel_dev(Yfr[ih], Y[ih])
    ver["full: forced_response body.heave against ridelab rtol 1e-10"] = rel_dev(Yfr[ch.index("body.heave")], Y[ch.index("body.heave")])
    for meth in ["RK45", "DOP853"]:
        Ys, _ = lin.solve_ivp(meth, 1e-6, 1e-9)
        ver[f"full: SciPy {meth} rtol 1e-6 against ridelab rtol 1e-10 (worst channel)"] = max(
            rel_dev(Ys[i], Y[i]) for i in range(len(Y)))
    # ridelab's own default run against its reference
    dflt = os.path.join(fd, "ridelab-default")
    ex.ridelab_run(ridelab, full, dflt)
    rd = timeseries(dflt)
    ver["full: ridelab DOPRI5 rtol 1e-6 (all channels) against ridelab rtol 1e-10 (worst channel)"] = max(
        rel_dev(rd[c], ref[c]) for c in ch)
    # C RK4 against ridelab RK4 (same step, states only)
    rk4dir = os.path.join(fd, "ridelab-rk4")
    ex.ridelab_run(ridelab, full, rk4dir, rk4_sets)
    rr = timeseries(rk4dir)
    crk = json.loads(sh([os.path.join(bindir, "linear_rk4"), os.path.join(fd, "model.txt"), os.path.join(fd, "road.txt"),
                         os.path.join(fd, "road.f64"), "1e-3", str(lin.m["duration"]), "1", os.path.join(fd, "c_rk4.f64")]))
    traj = np.fromfile(os.path.join(fd, "c_rk4.f64")).reshape(-1, len(states))
    ver["full: C RK4 1 ms against ridelab RK4 1 ms, states only (worst state)"] = max(
        rel_dev(traj[:, i], rr[s]) for i, s in enumerate(states))
    ver["full: C RK4 1 ms against ridelab DOPRI5 rtol 1e-10 (worst state)"] = max(
        rel_dev(traj[:, i], ref[s]) for i, s in enumerate(states))
    ver["full: ridelab RK4 1 ms against ridelab DOPRI5 rtol 1e-10 (worst state)"] = max(
        rel_dev(rr[s], ref[s]) for s in states)
    ver["full: C RK4 checksum (sum |x| over the trajectory) / the same from ridelab RK4 - 1"] = (
        crk["checksum"] / float(sum(np.abs(rr[s]).sum() for s in states)) - 1.0)

    # ---------------- verification: MR sedan ----------------
    mr = {}
    key_ch = ["body.heave", "body.pitch", "body.roll", "body.heave_acc", "fl.wheel", "rr.wheel", "fl.damper.z", "fl.damper.y", "fl.damper.u"]
    for name, label in [("mr-study001", "MR study001"), ("mr-spencer", "MR Spencer")]:
        d = os.path.join(work, name)
        car = MrSedan(work, name)
        mr[name] = car
        with open(os.path.join(d, "sets.json")) as f:
            sets = json.load(f)
        rf = timeseries(os.path.join(d, "ref"))
        stn = [*("body.heave body.pitch body.roll".split()), *(f"{c}.wheel" for c in CORNERS),
               *("body.heave_vel body.pitch_vel body.roll_vel".split()), *(f"{c}.wheel_vel" for c in CORNERS),
               *(f"{c}.damper.{s}" for c in CORNERS for s in "zyu")]
        cols = stn + ["body.heave_acc", "body.pitch_acc", "body.roll_acc"]

        def cdev(traj, ts, names=key_ch):
            return {n: rel_dev(traj[:, cols.index(n)], ts[n]) for n in names}

        exe = [os.path.join(bindir, "mr_dopri5"), os.path.join(d, "params.txt"), os.path.join(d, "road.txt"), os.path.join(d, "road.f64")]
        ct = json.loads(sh(exe + ["1", "1e-10", "1e-13", os.path.join(d, "c_tight.f64")]))
        traj = np.fromfile(os.path.join(d, "c_tight.f64")).reshape(-1, len(cols))
        dv = cdev(traj, rf)
        ver[f"{label}: C DOPRI5 rtol 1e-10 against ridelab rtol 1e-10, worst of {', '.join(key_ch)}"] = max(dv.values())
        ver[f"{label}: ... body.heave_acc"] = dv["body.heave_acc"]
        ver[f"{label}: ... body.heave"] = dv["body.heave"]
        ver[f"{label}: C rtol 1e-10 steps / ridelab rtol 1e-10 steps"] = f"{ct['steps']} / {car.p['ref_run']['steps']}, events {ct['events']} / {car.p['ref_run']['events']}"
        # default tolerances, both
        dd = os.path.join(d, "ridelab-default")
        mdef = ex.ridelab_run(ridelab, ex.SEDAN, dd, sets)
        rdf = timeseries(dd)
        cdf = json.loads(sh(exe + ["1", os.path.join(d, "c_default.f64")]))
        trd = np.fromfile(os.path.join(d, "c_default.f64")).reshape(-1, len(cols))
        ver[f"{label}: C DOPRI5 rtol 1e-6 against ridelab rtol 1e-6, worst key channel"] = max(cdev(trd, rdf).values())
        ver[f"{label}: ridelab rtol 1e-6 against ridelab rtol 1e-10, worst key channel"] = max(
            rel_dev(rdf[n], rf[n]) for n in key_ch)
        ver[f"{label}: C rtol 1e-6 against ridelab rtol 1e-10, worst key channel"] = max(cdev(trd, rf).values())
        r_ = mdef["run"]
        ver[f"{label}: steps / rejected / rhs evals / events, C vs ridelab (rtol 1e-6)"] = (
            f"{cdf['steps']}/{cdf['rejected']}/{cdf['rhs_evals']}/{cdf['events']} vs "
            f"{r_['steps']}/{r_['rejected_steps']}/{r_['rhs_evals']}/{r_['events']}")
        # The NumPy right-hand side on ridelab's own states and road: accelerations exact?
        Xr = np.array([rf[n] for n in stn])
        zr = np.array([rf[f"{c}.road"] for c in CORNERS])
        vr = np.array([rf[f"{c}.road_rate"] for c in CORNERS])
        fr = car.f(Xr, zr, vr)
        ver[f"{label}: NumPy RHS on ridelab's states and road, body heave/pitch/roll acc against ridelab's channels"] = max(
            rel_dev(fr[7 + j], rf[f"body.{ax}_acc"]) for j, ax in enumerate(["heave", "pitch", "roll"]))
        f0 = car.rhs(0.0, car.x0.copy())
        sol, acc = car.solve_ivp("RK45")
        pd = {n: rel_dev(sol.y[stn.index(n)], rf[n]) for n in key_ch if n in stn}
        pd["body.heave_acc"] = rel_dev(acc, rf["body.heave_acc"])
        ver[f"{label}: SciPy RK45 rtol 1e-6 (NumPy RHS) against ridelab rtol 1e-10, worst key channel"] = max(pd.values())
        ver[f"{label}: SciPy RK45 nfev / ridelab rhs evals"] = f"{sol.nfev} / {r_['rhs_evals']}"
        assert np.all(np.abs(f0[:14]) < 1e-12)

    for k, v in ver.items():
        print(f"  {k}: {v if isinstance(v, str) else f'{v:.2e}'}", file=sys.stderr)

    # ---------------- timing, round-robin ----------------
    runs = os.path.join(work, "runs")
    os.makedirs(runs, exist_ok=True)
    cases = []  # (case, tool, fn, rounds)

    def add(case, tool, fn, n=rounds, note=""):
        cases.append(dict(case=case, tool=tool, fn=fn, n=n, times=[], note=note, extra={}))

    def rl(scn, sets, tag):
        def f(c):
            r = ridelab_time(ridelab, scn, os.path.join(runs, tag), sets)
            c["extra"] = {k: r[k] for k in ("steps", "rejected_steps", "rhs_evals", "events")}
            return r["wall_time_s"]
        return f

    def cexe(args, tag):
        def f(c):
            r = json.loads(sh(args))
            c["extra"] = {k: r[k] for k in ("steps", "rhs_evals") if k in r}
            return r["median_s"]
        return f

    def py(fn):
        def f(c):
            t0 = time.perf_counter()
            fn()
            return time.perf_counter() - t0
        return f

    F = "full-random (linear, 10 s, 1 kHz)"
    add(F, "ridelab DOPRI5, all 57 channels", rl(full, [], "full-dopri5"))
    add(F, "ridelab RK4 1 ms, states only", rl(full, rk4_sets, "full-rk4"))
    add(F, "ridelab DOPRI5, output_rate 1 Hz (diagnostic)", rl(full, ["simulation.output_rate=1"], "full-dopri5-1hz"))
    add(F, "ridelab RK4 1 ms, output_rate 1 Hz (diagnostic)", rl(full, rk4_sets[:2] + ["simulation.output_rate=1"], "full-rk4-1hz"))
    add(F, "C RK4 1 ms, states only", cexe([os.path.join(bindir, "linear_rk4"), os.path.join(fd, "model.txt"), os.path.join(fd, "road.txt"),
                                            os.path.join(fd, "road.f64"), "1e-3", str(lin.m["duration"]), "1"], "crk4"))
    add(F, "python-control forced_response, all 57 outputs", py(lambda: lin.forced_response(sysc)))
    add(F, "SciPy solve_ivp RK45 rtol 1e-6, all 57 outputs", py(lambda: lin.solve_ivp("RK45", 1e-6, 1e-9)))
    add(F, "SciPy solve_ivp DOP853 rtol 1e-6, all 57 outputs", py(lambda: lin.solve_ivp("DOP853", 1e-6, 1e-9)))
    for name, label in [("mr-study001", "MR sedan, study 001 dampers (8 s)"), ("mr-spencer", "MR sedan, Spencer dampers x0.555, 1.125 V (8 s)")]:
        d = os.path.join(work, name)
        with open(os.path.join(d, "sets.json")) as f:
            sets = json.load(f)
        car = mr[name]
        add(label, "ridelab DOPRI5 rtol 1e-6, 1 ms sampling", rl(ex.SEDAN, sets, name))
        add(label, "ridelab DOPRI5, command sampled once (diagnostic)", rl(ex.SEDAN, sets + ["control.sample_time=8.0"], name + "-once"))
        add(label, "C DOPRI5 rtol 1e-6, 1 ms sampling", cexe([os.path.join(bindir, "mr_dopri5"), os.path.join(d, "params.txt"),
                                                              os.path.join(d, "road.txt"), os.path.join(d, "road.f64"), "1"], "c" + name))
        add(label, "SciPy solve_ivp RK45 rtol 1e-6, one call", py(lambda car=car: car.solve_ivp("RK45")), n=slow_rounds)
        add(label, "SciPy solve_ivp Radau rtol 1e-6, one call", py(lambda car=car: car.solve_ivp("Radau")), n=slow_rounds)

    # warm-up (Python imports, first-call caches), not timed
    lin.forced_response(sysc)
    lin.solve_ivp("RK45", 1e-6, 1e-9)
    nmax = max(c["n"] for c in cases)
    for r in range(nmax):
        for c in cases:
            if r < c["n"]:
                c["times"].append(c["fn"](c))
        print(f"  round {r + 1}/{nmax} done", file=sys.stderr)

    # ---------------- table ----------------
    env = dict(
        cpu=next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor()),
        cores=os.cpu_count(),
        loadavg=os.getloadavg(),
        python=platform.python_version(),
        numpy=np.__version__,
        scipy=scipy.__version__,
        control=control.__version__,
        cc=cc_version,
        cflags=a.cflags,
        ridelab=sh([ridelab, "--version"]).strip(),
        rounds=rounds,
        slow_rounds=slow_rounds,
    )
    res = dict(environment=env, verification=ver,
               timings=[{k: c[k] for k in ("case", "tool", "times", "extra")} for c in cases])
    with open(os.path.join(work, "results.json"), "w") as f:
        json.dump(res, f, indent=1)
    table = make_table(res)
    print(table)
    with open(os.path.join(work, "table.md"), "w") as f:
        f.write(table + "\n")


def make_table(res):
    env, ver, cases = res["environment"], res["verification"], res["timings"]

    def med(c):
        return statistics.median(c["times"])

    lines = [f"Machine: {env['cpu']}, {env['cores']} cores, load average at the end {env['loadavg'][0]:.2f}; "
             f"{env['ridelab']}; Python {env['python']}, NumPy {env['numpy']}, SciPy {env['scipy']}, "
             f"python-control {env['control']}; {env['cc']} {env['cflags']}. Medians of {env['rounds']} rounds "
             f"({env['slow_rounds']} for SciPy on the MR sedan).\n"]
    for case in dict.fromkeys(c["case"] for c in cases):
        cs = [c for c in cases if c["case"] == case]
        base = cs[0]
        rk = next((x for x in cs if x["tool"].startswith("ridelab RK4 1 ms, states")), None)
        lines.append(f"### {case}\n")
        lines.append("| tool | ratio of medians | ratio of minima | median | min–max | steps | rhs evals |")
        lines.append("|---|---|---|---|---|---|---|")
        for c in cs:
            mn = min(c["times"])
            if c["tool"].startswith("C RK4") and rk is not None:
                r1 = f"ridelab RK4 states-only / C = **{med(rk) / med(c):.2f}**"
                r2 = f"{min(rk['times']) / mn:.2f}"
            elif c is base:
                r1 = r2 = "baseline"
            elif c["tool"].startswith("ridelab"):
                r1 = f"{med(c) / med(base):.2f} of baseline"
                r2 = f"{mn / min(base['times']):.2f}"
            else:
                r1 = f"peer / ridelab = **{med(c) / med(base):.2f}**"
                r2 = f"{mn / min(base['times']):.2f}"
            lines.append(f"| {c['tool']} | {r1} | {r2} | {med(c) * 1e3:.2f} ms | {mn * 1e3:.2f}–{max(c['times']) * 1e3:.2f} ms | "
                         f"{c['extra'].get('steps', '')} | {c['extra'].get('rhs_evals', '')} |")
        lines.append("")
    lines.append("### Verification (max |peer − reference| / max |reference| per channel)\n")
    lines.append("| check | value |")
    lines.append("|---|---|")
    for k, v in ver.items():
        lines.append(f"| {k} | {v if isinstance(v, str) else f'{v:.2e}'} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
