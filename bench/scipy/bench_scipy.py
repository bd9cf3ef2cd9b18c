#!/usr/bin/env python3
"""SciPy solve_ivp baseline for the ridelab time-domain benchmarks.

    cd bench/scipy && python3 bench_scipy.py

Cases (10 s simulated, 1 kHz output via t_eval, zero initial state,
piecewise integration restarted at every road breakpoint time):
  quarter_bump_hole   quarter car on bump-hole-A at 30 m/s
  full_two_track      full car, left = bump-hole-A, right = bump-hole-A shifted +9 m
each with RK45 (rtol 1e-6, atol 1e-9) and DOP853 (rtol 1e-9, atol 1e-12).
The right-hand side is the matrix form x' = A x + B u(t), u = [z_r, z_r'] per
corner. Best of 5 wall-clock runs. Writes results.json next to this script.
"""
import bisect
import json
import math
import os
import platform
import sys
import time

import numpy as np
import scipy
from scipy.integrate import DOP853, RK45, solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))

P = dict(m_s=1200.0, I_pitch=2100.0, I_roll=1800.0, m_u=50.0, k_s=18000.0, c_s=1200.0,
         k_t=180000.0, c_t=120.0, a=1.1, b=1.1, track=1.5, V=30.0)
T_END = 10.0
DT_OUT = 1e-3
REPEATS = 5
METHODS = {"RK45": RK45, "DOP853": DOP853}
SOLVERS = [("RK45", 1e-6, 1e-9), ("DOP853", 1e-9, 1e-12)]


class BumpHole:
    def __init__(self, s0, E=1.5, H=0.1, Lb=3.0, G=6.0, D=0.1, Lh=3.0):
        self.E, self.k = E, math.pi / E
        self.bp = [s0, s0 + E, s0 + E + Lb, s0 + 2 * E + Lb, s0 + 2 * E + Lb + G,
                   s0 + 3 * E + Lb + G, s0 + 3 * E + Lb + G + Lh, s0 + 4 * E + Lb + G + Lh]
        # per segment (between bp[i-1], bp[i]): (kind, amplitude)
        self.H, self.D = H, D

    def eval(self, s):
        """(h, dh/ds) at distance s."""
        i = bisect.bisect_right(self.bp, s)
        if i == 0 or i == 8:
            return 0.0, 0.0
        k = self.k
        xi = s - self.bp[i - 1]
        if i == 1:
            return 0.5 * self.H * (1.0 - math.cos(k * xi)), 0.5 * self.H * k * math.sin(k * xi)
        if i == 2:
            return self.H, 0.0
        if i == 3:
            return 0.5 * self.H * (1.0 + math.cos(k * xi)), -0.5 * self.H * k * math.sin(k * xi)
        if i == 4:
            return 0.0, 0.0
        if i == 5:
            return -0.5 * self.D * (1.0 - math.cos(k * xi)), -0.5 * self.D * k * math.sin(k * xi)
        if i == 6:
            return -self.D, 0.0
        return -0.5 * self.D * (1.0 + math.cos(k * xi)), 0.5 * self.D * k * math.sin(k * xi)


def build(topology):
    """Return (A, B, corners) with corners = [(x, y, lag, track)]."""
    a, b, hw = P["a"], P["b"], P["track"] / 2
    if topology == "quarter":
        corners, dofs, mb = [(0.0, 0.0)], ["heave"], P["m_s"] / 4
        inertia = {}
    else:
        corners = [(a, hw), (a, -hw), (-b, hw), (-b, -hw)]
        dofs, mb = ["heave", "pitch", "roll"], P["m_s"]
        inertia = {"pitch": P["I_pitch"], "roll": P["I_roll"]}
    nb, nc = len(dofs), len(corners)
    n = nb + nc
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    Kr, Cr = np.zeros((n, nc)), np.zeros((n, nc))
    M[:nb, :nb] = np.diag([mb if d == "heave" else inertia[d] for d in dofs])
    for i, (x, y) in enumerate(corners):
        g = np.array([{"heave": 1.0, "pitch": x, "roll": y}[d] for d in dofs])
        w = nb + i
        M[w, w] = P["m_u"]
        for mat, ks, kt in ((K, P["k_s"], P["k_t"]), (C, P["c_s"], P["c_t"])):
            mat[:nb, :nb] += ks * np.outer(g, g)
            mat[:nb, w] -= ks * g
            mat[w, :nb] -= ks * g
            mat[w, w] += ks + kt
        Kr[w, i], Cr[w, i] = P["k_t"], P["c_t"]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.block([[np.zeros((n, 2 * nc))], [Mi @ Kr, Mi @ Cr]])
    x_front = max(c[0] for c in corners)
    info = [(x, y, x_front - x, "right" if y < 0 else "left") for x, y in corners]
    return A, B, info


def make_rhs(A, B, corners, tracks):
    V = P["V"]
    nc = len(corners)
    lanes = [(tracks[tr], lag) for _, _, lag, tr in corners]
    u = np.empty(2 * nc)

    def rhs(t, x):
        s = V * t
        for i, (prof, lag) in enumerate(lanes):
            h, dh = prof.eval(s - lag)
            u[i] = h
            u[nc + i] = V * dh
        return A @ x + B @ u

    return rhs


def breakpoint_times(corners, tracks, t_end):
    ts = sorted({(bp + lag) / P["V"] for _, _, lag, tr in corners for bp in tracks[tr].bp})
    out = []
    for t in ts:
        if 0.0 < t < t_end and (not out or t - out[-1] > 1e-12):
            out.append(t)
    return out


def counting(method):
    """Subclass of a solve_ivp method class that counts accepted steps."""
    base = METHODS[method]

    class Counting(base):
        accepted = 0

        def _step_impl(self):
            ok, msg = super()._step_impl()
            if ok:
                type(self).accepted += 1
            return ok, msg

    return Counting


def run(A, B, corners, tracks, method, rtol, atol, count_steps=False):
    """Piecewise solve; returns (Y[n_out, n_state], nfev, n_steps or None).

    count_steps=True runs the identical computation (same t_eval, same step
    sequence) with a step-counting solver subclass; it is not timed.
    """
    rhs = make_rhs(A, B, corners, tracks)
    t_out = np.arange(int(round(T_END / DT_OUT)) + 1) * DT_OUT
    edges = [0.0] + breakpoint_times(corners, tracks, T_END) + [T_END]
    Y = np.empty((len(t_out), A.shape[0]))
    y = np.zeros(A.shape[0])
    nfev = 0
    meth = counting(method) if count_steps else method
    lo = 0
    for j in range(len(edges) - 1):
        ta, tb = edges[j], edges[j + 1]
        last = j == len(edges) - 2
        hi = len(t_out) if last else int(np.searchsorted(t_out, tb, side="left"))
        te = t_out[lo:hi]
        if not (len(te) and te[-1] == tb):
            te = np.append(te, tb)  # also yields the state at tb for the restart
        sol = solve_ivp(rhs, (ta, tb), y, method=meth, rtol=rtol, atol=atol, t_eval=te)
        if not sol.success:
            raise RuntimeError(sol.message)
        Y[lo:hi] = sol.y[:, : hi - lo].T
        nfev += sol.nfev
        y = sol.y[:, -1].copy()
        lo = hi
    return Y, nfev, (meth.accepted if count_steps else None)


FIXTURES = os.path.join(HERE, "..", "..", "crates", "ridelab", "tests", "fixtures")
FIXTURE_COLS = {  # case -> (fixture file, [(column name, state index)])
    "quarter_bump_hole": ("quarter_bump_hole.csv", [("body.heave", 0), ("wheel.wheel", 1)]),
    "full_two_track": ("full_two_track.csv", [("body.heave", 0), ("body.pitch", 1), ("body.roll", 2),
                                              ("fl.wheel", 3), ("rr.wheel", 6)]),
}


def error_vs_fixture(case, Y):
    """max |Y - fixture| / peak |fixture| over the fixture's 0..3 s (2 ms grid), per column."""
    fn, cols = FIXTURE_COLS[case]
    path = os.path.join(FIXTURES, fn)
    if not os.path.exists(path):
        return None
    with open(path) as f:
        header = f.readline().strip().split(",")
    ref = np.loadtxt(path, delimiter=",", skiprows=1)
    idx = np.arange(ref.shape[0]) * 2  # fixture t_k = k*2 ms, bench t_j = j*1 ms
    out = {}
    for name, si in cols:
        r = ref[:, header.index(name)]
        out[name] = float(np.max(np.abs(Y[idx, si] - r)) / np.max(np.abs(r)))
    return out


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def main():
    cases = {
        "quarter_bump_hole": ("quarter", {"left": BumpHole(3.0), "right": BumpHole(3.0)}),
        "full_two_track": ("full", {"left": BumpHole(3.0), "right": BumpHole(12.0)}),
    }
    results = {}
    for cname, (topo, tracks) in cases.items():
        A, B, corners = build(topo)
        for method, rtol, atol in SOLVERS:
            key = f"{cname}/{method}"
            Y0, nfev0, nsteps = run(A, B, corners, tracks, method, rtol, atol, count_steps=True)
            times = []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                Y, nfev, _ = run(A, B, corners, tracks, method, rtol, atol)
                times.append(time.perf_counter() - t0)
            assert nfev == nfev0 and np.array_equal(Y, Y0), (nfev, nfev0)
            best = min(times)
            results[key] = {
                "method": method,
                "rtol": rtol,
                "atol": atol,
                "n_state": int(A.shape[0]),
                "n_pieces": len(breakpoint_times(corners, tracks, T_END)) + 1,
                "n_outputs": int(Y.shape[0]),
                "wall_time_s": best,
                "wall_times_s": times,
                "simulated_s": T_END,
                "real_time_factor": T_END / best,
                "nfev": int(nfev),
                "n_steps": int(nsteps),
                "us_per_rhs_eval": 1e6 * best / nfev,
                "max_rel_error_vs_fixture_0_3s": error_vs_fixture(cname, Y),
            }
            r = results[key]
            print(f"{key:28s} wall {best * 1e3:8.2f} ms  RTF {r['real_time_factor']:8.1f}x  "
                  f"nfev {nfev:6d}  steps {nsteps:5d}  {r['us_per_rhs_eval']:.2f} us/eval")
            err = r["max_rel_error_vs_fixture_0_3s"]
            if err:
                print("    rel. error vs DOP853 1e-12 fixture: " + ", ".join(f"{k} {v:.2e}" for k, v in err.items()))
    env = {
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "platform": platform.platform(),
        "processor": platform.processor(),
        "cpu_model": cpu_model(),
        "cpu_count": os.cpu_count(),
        "repeats": REPEATS,
        "timing": "best of repeats, time.perf_counter around the full piecewise solve (t_eval at 1 kHz)",
    }
    out = {"environment": env, "cases": results}
    with open(os.path.join(HERE, "results.json"), "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print(json.dumps(env, indent=1))


if __name__ == "__main__":
    main()
