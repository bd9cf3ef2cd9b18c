#!/usr/bin/env python3
"""SciPy solve_ivp baseline for the nonlinear half-car (Bouc-Wen MR dampers) bump run.

    cd bench/scipy && python3 bench_ts_halfcar.py

Model: half car in pitch, 12 states
  x = [z, theta, z_uf, z_ur, z', theta', z_uf', z_ur', z_f, z_r, if_off, ir_off]
with a Bouc-Wen MR damper and a first-order coil (eta = 100 1/s) at each end.
Currents follow u = [mid + half sin(pi t) - i0, mid - half sin(pi t) - i0].
Road: raised-cosine bump h = 0.04 m, T = 0.25 s, front at 0.5 s, rear at 3.0 s.

5 s simulated, output at 500 Hz through t_eval (2501 samples), integrated piecewise
between the road kinks 0.5, 0.75, 3.0, 3.25 s (a new solve_ivp call per piece,
restarted from the previous piece's end state). DOP853 and RK45, both at
rtol 1e-10, atol 1e-13, max_step 5 ms. Best of 3 wall-clock runs (time.perf_counter).

If /tmp/ts-validate/validation-bump.csv exists (written by the Rust tool), the
DOP853 solution is compared with its nonlinear.<state> columns. The largest
difference (a few 1e-6 of peak) is in the Bouc-Wen states front/rear.damper.z:
the |dDelta/dt| term makes the right-hand side non-smooth where a damper reverses,
and DOP853's 7th-order dense output (used for t_eval, not error-controlled) is
inaccurate across those kinks. At DOP853's own step points the damper states agree
with a fine reference to ~3e-8; body and wheel states agree to ~1e-8 everywhere.
SciPy's DOP853 nfev includes the 3 extra evaluations per step for dense output.
Prints results only; writes no files.
"""
import math
import os
import platform
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp
from bench_scipy import cpu_model  # same directory; shared with the vehicle benchmark

# ---------------------------------------------------------------- parameters (SI)
M, I = 600.0, 1050.0
A_F, B_R = 1.1, 1.1
M_U = 50.0
K_S = 18000.0
K_T = 180000.0
C_A, C_B = 800.0, 1800.0
K_A, K_B = 300.0, 600.0
AL_A, AL_B = 8000.0, 40000.0
GAMMA = BETA = 3e5
DELTA = 60.0
ETA = 100.0
I0 = 0.965
I_MIN, I_MAX = 0.18, 1.75
MID = 0.5 * (I_MIN + I_MAX)
HALF = 0.45 * (I_MAX - I_MIN)

H_BUMP, T_BUMP = 0.04, 0.25
T0_FRONT, T0_REAR = 0.5, 3.0
T_END = 5.0
DT_OUT = 0.002
EDGES = [0.0, 0.5, 0.75, 3.0, 3.25, T_END]

RTOL, ATOL, MAX_STEP = 1e-10, 1e-13, 0.005
METHODS = ["DOP853", "RK45"]
REPEATS = 3

STATE_NAMES = ["body.heave", "body.pitch", "front.wheel", "rear.wheel",
               "body.heave_vel", "body.pitch_vel", "front.wheel_vel", "rear.wheel_vel",
               "front.damper.z", "rear.damper.z", "front.damper.i", "rear.damper.i"]
VALIDATION_CSV = "/tmp/ts-validate/validation-bump.csv"

TWO_PI_OVER_T = 2.0 * math.pi / T_BUMP
PI = math.pi
sin, cos = math.sin, math.cos


def road(t, t0):
    """Raised-cosine bump height at time t for a bump starting at t0."""
    if t0 <= t <= t0 + T_BUMP:
        return 0.5 * H_BUMP * (1.0 - cos(TWO_PI_OVER_T * (t - t0)))
    return 0.0


def commands(t):
    """Current command offsets (u_f, u_r) relative to i0."""
    s = HALF * sin(PI * t)
    return MID + s - I0, MID - s - I0


def rhs(t, x):
    """x' for the 12-state half car.

    With only 12 states, scalar float arithmetic is cheaper than building small
    NumPy arrays on every call, so the state is unpacked once and the result is
    returned as one array.
    """
    z, th, zuf, zur, vz, vth, vuf, vur, bwf, bwr, iof, ior = x.tolist()
    zrf = road(t, T0_FRONT)
    zrr = road(t, T0_REAR)
    uf, ur = commands(t)

    # suspension deflections and rates
    df = z + A_F * th - zuf
    dr = z - B_R * th - zur
    ddf = vz + A_F * vth - vuf
    ddr = vz - B_R * vth - vur

    # MR damper forces (Bouc-Wen), currents i = i0 + offset
    i_f = I0 + iof
    i_r = I0 + ior
    Ff = (C_A + C_B * i_f) * ddf + (K_A + K_B * i_f) * df + (AL_A + AL_B * i_f) * bwf
    Fr = (C_A + C_B * i_r) * ddr + (K_A + K_B * i_r) * dr + (AL_A + AL_B * i_r) * bwr
    ff = K_S * df + Ff
    fr = K_S * dr + Fr

    # Bouc-Wen internal states
    eps_f = -GAMMA * abs(ddf) * abs(bwf) - BETA * ddf * bwf
    eps_r = -GAMMA * abs(ddr) * abs(bwr) - BETA * ddr * bwr

    return np.array([
        vz, vth, vuf, vur,
        -(ff + fr) / M,
        (-A_F * ff + B_R * fr) / I,
        (ff - K_T * (zuf - zrf)) / M_U,
        (fr - K_T * (zur - zrr)) / M_U,
        DELTA * ddf + eps_f * bwf,
        DELTA * ddr + eps_r * bwr,
        ETA * (uf - iof),
        ETA * (ur - ior),
    ])


def initial_state():
    x0 = np.zeros(12)
    x0[10], x0[11] = commands(0.0)
    return x0


T_OUT = np.arange(int(round(T_END / DT_OUT)) + 1) * DT_OUT


def run(method):
    """Piecewise solve over EDGES; returns (Y[2501, 12], nfev, n_pieces)."""
    Y = np.empty((len(T_OUT), 12))
    y = initial_state()
    nfev = 0
    lo = 0
    for j in range(len(EDGES) - 1):
        ta, tb = EDGES[j], EDGES[j + 1]
        last = j == len(EDGES) - 2
        # samples in [ta, tb) (and tb itself on the last piece); tolerance guards 0.002*k rounding
        hi = len(T_OUT) if last else int(np.searchsorted(T_OUT, tb - 1e-9, side="left"))
        te = T_OUT[lo:hi].copy()
        if len(te) and te[0] < ta:
            te[0] = ta  # e.g. 0.002*375 sits an ulp below 0.75
        if not (len(te) and te[-1] == tb):
            te = np.append(te, tb)  # extra point: the state at tb for the restart
        sol = solve_ivp(rhs, (ta, tb), y, method=method, rtol=RTOL, atol=ATOL,
                        max_step=MAX_STEP, t_eval=te)
        if not sol.success:
            raise RuntimeError(sol.message)
        Y[lo:hi] = sol.y[:, : hi - lo].T
        nfev += sol.nfev
        y = sol.y[:, -1].copy()
        lo = hi
    return Y, nfev, len(EDGES) - 1


def cross_check(Y):
    """max over states of max|Y - ref| / peak|ref|, per state too. None if no CSV."""
    if not os.path.exists(VALIDATION_CSV):
        return None
    with open(VALIDATION_CSV) as f:
        header = f.readline().strip().split(",")
    ref = np.loadtxt(VALIDATION_CSV, delimiter=",", skiprows=1)
    t_ref = ref[:, header.index("t")]
    if len(t_ref) != len(T_OUT) or np.max(np.abs(t_ref - T_OUT)) > 1e-9:
        raise RuntimeError(f"{VALIDATION_CSV}: sample times differ from the 500 Hz grid")
    per_state = {}
    for k, name in enumerate(STATE_NAMES):
        r = ref[:, header.index("nonlinear." + name)]
        # ridelab records the coil current itself; here it is the offset from i0 = MID.
        if name.endswith(".damper.i"):
            r = r - MID
        peak = np.max(np.abs(r))
        diff = np.max(np.abs(Y[:, k] - r))
        per_state[name] = (float(diff / peak) if peak > 0 else float(diff), float(peak), float(diff))
    return per_state


def main():
    print(f"half car, 12 states, {T_END:g} s, {len(T_OUT)} outputs at {1 / DT_OUT:g} Hz, "
          f"pieces {EDGES}, rtol {RTOL:g} atol {ATOL:g} max_step {MAX_STEP:g}")
    results = {}
    for method in METHODS:
        Y0, nfev0, npieces = run(method)  # warm-up, also the reference for repeatability
        times = []
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            Y, nfev, _ = run(method)
            times.append(time.perf_counter() - t0)
        assert nfev == nfev0 and np.array_equal(Y, Y0)
        best = min(times)
        results[method] = dict(Y=Y, nfev=nfev, best=best, times=times, rtf=T_END / best)
        print(f"{method:7s} wall {best * 1e3:9.1f} ms (runs: "
              + ", ".join(f"{t * 1e3:.1f}" for t in times)
              + f")  RTF {T_END / best:7.2f}x  nfev {nfev:7d}  {1e6 * best / nfev:.2f} us/eval")

    checks = {}
    for method in METHODS:
        checks[method] = cross_check(results[method]["Y"])
    if checks["DOP853"] is None:
        print(f"cross-check: {VALIDATION_CSV} not found, skipped")
    else:
        print(f"cross-check vs {VALIDATION_CSV} (nonlinear.<state>), max|diff| / peak:")
        for name in STATE_NAMES:
            rel, peak, diff = checks["DOP853"][name]
            print(f"    {name:22s} peak {peak:10.3e}  max|diff| {diff:9.2e}  rel {rel:9.2e}")

    d = results["DOP853"]
    r = results["RK45"]
    dy = np.max(np.abs(d["Y"] - r["Y"]) / np.maximum(np.max(np.abs(d["Y"]), axis=0), 1e-300))
    print()
    print("==== summary ====")
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"{platform.platform()}")
    print(f"cpu: {cpu_model()} ({os.cpu_count()} logical CPUs)")
    for method in METHODS:
        res = results[method]
        line = (f"{method:7s} best of {REPEATS}: {res['best'] * 1e3:9.1f} ms  "
                f"real-time factor {res['rtf']:7.2f}x  nfev {res['nfev']}")
        if checks[method] is not None:
            worst = max(checks[method].items(), key=lambda kv: kv[1][0])
            line += f"  max rel diff vs Rust {worst[1][0]:.2e} ({worst[0]})"
        print(line)
    print(f"DOP853 vs RK45 max rel diff: {dy:.2e}")


if __name__ == "__main__":
    main()
