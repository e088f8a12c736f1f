#!/usr/bin/env python3
"""How well can any along-path estimator place 1 Hz fixes on the right side of a road change?

Takes SUMO's true positions (truth.csv of fcd_to_tracks.py), walks each vehicle's true path, adds
Gaussian noise of SIGMA metres along the path to every fix, and estimates each fix's path coordinate
from the noisy ones with the look-ahead the online matcher has (LAG later fixes) by several smoothers.
A road-stretch fix is wrong when a true road change lies between its true and estimated coordinate.
The matcher itself (kestrel gis match) is not involved: this bounds what better smoothing could gain.

usage: along_bound.py TRUTH.csv [--sigma-m 5] [--lag 12] [--every 2] [--seed 5]
needs numpy (Debian python3-numpy)
"""
import argparse
import collections
import csv
import math

import numpy as np


def poly(ts, us, i, w, lag, tricube=False, deg=2):
    t0 = ts[i]
    sel = [j for j in range(max(0, i - 40), min(len(ts), i + lag + 1)) if abs(ts[j] - t0) <= w]
    if len(sel) < deg + 2:
        return us[i]
    t = ts[sel] - t0
    wt = np.sqrt((1 - (np.abs(t) / (w + 1)) ** 3) ** 3) if tricube else None
    return np.polyfit(t, us[sel], deg, w=wt)[-1]


def rts(ts, us, i, q, lag, r, accel, back=30):
    """Fixed-interval Rauch-Tung-Striebel smoother (constant velocity or acceleration) over
    [i - back, i + lag], its estimate at fix i."""
    sel = list(range(max(0, i - back), min(len(ts), i + lag + 1)))
    n = 3 if accel else 2
    x = np.zeros(n)
    x[0] = us[sel[0]]
    P = np.diag([r, 100.0, 10.0][:n])
    xf, pf, xp, pp, As = [], [], [], [], []
    for jj, j in enumerate(sel):
        A = np.eye(n)
        if jj > 0:
            dt = ts[j] - ts[sel[jj - 1]]
            if accel:
                A = np.array([[1, dt, dt * dt / 2], [0, 1, dt], [0, 0, 1]])
                Q = q * np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                                  [dt**3 / 6, dt**2 / 2, dt]])
            else:
                A = np.array([[1, dt], [0, 1]])
                Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
            x = A @ x
            P = A @ P @ A.T + Q
        As.append(A)
        xp.append(x.copy())
        pp.append(P.copy())
        K = P[:, 0] / (P[0, 0] + r)
        x = x + K * (us[j] - x[0])
        P = P - np.outer(K, P[0, :])
        xf.append(x.copy())
        pf.append(P.copy())
    j0 = sel.index(i)
    xs = xf[-1]
    for jj in range(len(sel) - 2, j0 - 1, -1):
        C = pf[jj] @ As[jj + 1].T @ np.linalg.inv(pp[jj + 1])
        xs = xf[jj] + C @ (xs - xp[jj + 1])
    return xs[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("truth")
    ap.add_argument("--sigma-m", type=float, default=5)
    ap.add_argument("--lag", type=int, default=12)
    ap.add_argument("--every", type=int, default=2, help="use every N-th vehicle (speed)")
    ap.add_argument("--seed", type=int, default=5)
    a = ap.parse_args()
    rows = collections.defaultdict(list)
    for r in csv.DictReader(open(a.truth)):
        rows[r["track_id"]].append(r)
    rng = np.random.default_rng(a.seed)
    r2 = a.sigma_m**2
    L = a.lag
    estimators = {
        "raw projection": lambda ts, us, i: us[i],
        "parabola +-5 s (the matcher's)": lambda ts, us, i: poly(ts, us, i, 5, L),
        "tricube parabola +-6 s": lambda ts, us, i: poly(ts, us, i, 6, L, True),
        "tricube parabola +-8 s": lambda ts, us, i: poly(ts, us, i, 8, L, True),
        "RTS const. velocity q=1": lambda ts, us, i: rts(ts, us, i, 1, L, r2, False),
        "RTS const. velocity q=3": lambda ts, us, i: rts(ts, us, i, 3, L, r2, False),
        "RTS const. velocity q=6": lambda ts, us, i: rts(ts, us, i, 6, L, r2, False),
        "RTS const. accel. q=1": lambda ts, us, i: rts(ts, us, i, 1, L, r2, True),
        "RTS const. accel. q=3": lambda ts, us, i: rts(ts, us, i, 3, L, r2, True),
    }
    err = collections.defaultdict(list)
    wrong = collections.Counter()
    n_road = 0
    for _, track in list(rows.items())[:: a.every]:
        lat0 = float(track[0]["true_lat"])
        k = 111320 * math.cos(math.radians(lat0))
        xy = np.array([(float(r["true_lon"]) * k, float(r["true_lat"]) * 111320) for r in track])
        u = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        ts = np.array([float(r["t"]) for r in track])
        label = [(r["road_id"], r["direction"]) if r["junction"] == "0" else None for r in track]
        changes = [(u[i] + u[i + 1]) / 2 for i in range(len(track) - 1) if label[i] != label[i + 1]]
        us = u + rng.normal(0, a.sigma_m, len(u))
        for i in range(len(track)):
            if label[i] is None:
                continue
            n_road += 1
            for name, f in estimators.items():
                e = f(ts, us, i)
                err[name].append(e - u[i])
                lo, hi = sorted((e, u[i]))
                wrong[name] += any(lo < c < hi for c in changes)
    print(f"{n_road} road-stretch fixes; sigma {a.sigma_m} m along the path; look-ahead {a.lag} fixes")
    for name in estimators:
        v = np.array(err[name])
        print(f"  {name:32s} RMS {np.sqrt((v**2).mean()):.2f} m   wrong side of a road change: {wrong[name]}")


if __name__ == "__main__":
    main()
