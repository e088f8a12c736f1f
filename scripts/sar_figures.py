#!/usr/bin/env python3
"""Search-and-rescue figures (docs/MISSIONS.md): `kestrel mission run --scene random:SEED` (11 bodies,
3-6 distractors, two UAVs, thesis-like noise) over the built-in area for each seed, one table row
per seed and the mean: recall, precision, mean geolocation error, coverage, landing error per UAV,
closest approach between the UAVs, wall time. Seeds 1-5 are the ones the detector was tuned on;
101-110 were only reported on (never tuned on).

usage: scripts/sar_figures.py [--kestrel build/apps/kestrel/kestrel] [--seeds 101-110] [--detector thesis]
                              [--check]     (exit 1 unless every seed meets the issue's targets)
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

AREA = "58.40000,15.52000,58.40144,15.52412"  # tasks::default_area()


def seeds_of(spec):
    out = []
    for part in spec.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kestrel", default="build/apps/kestrel/kestrel")
    ap.add_argument("--seeds", default="101-110")
    ap.add_argument("--detector", default="thesis")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    rows, ok = [], True
    print("| seed | found | false pos. | recall | precision | mean error m | coverage % | landing m (UAV 0 / 1) | closest m | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds_of(a.seeds):
            out = os.path.join(tmp, str(seed))
            t0 = time.monotonic()
            r = subprocess.run([a.kestrel, "mission", "run", "--scene", "random:%d" % seed, "--area", AREA,
                                "--detector", a.detector, "--out", out], capture_output=True, text=True)
            wall = time.monotonic() - t0
            if r.returncode not in (0, 1) or not os.path.exists(os.path.join(out, "summary.json")):
                print("seed %d: exit %d %s" % (seed, r.returncode, r.stderr), file=sys.stderr)
                return 2
            s = json.load(open(os.path.join(out, "summary.json")))
            land = [u["landing_error_m"] for u in s["uavs"]]
            row = dict(seed=seed, found=s["bodies_found"], n=s["bodies_in_scene"], fp=s["false_positives"],
                       recall=s["recall"], precision=s["precision"], err=s["mean_geolocation_error_m"],
                       cov=s["coverage_pct"], land=land, sep=s["separation"]["min_m"], wall=wall,
                       landed=all(u["landed"] for u in s["uavs"]))
            rows.append(row)
            print("| %d | %d/%d | %d | %.3f | %.3f | %.2f | %.2f | %s | %.1f | %.1f |" % (
                seed, row["found"], row["n"], row["fp"], row["recall"], row["precision"], row["err"], row["cov"],
                " / ".join("%.2f" % x for x in land), row["sep"], wall))
            ok = ok and row["landed"] and row["recall"] == 1 and row["precision"] >= 0.95 and row["err"] <= 1 and \
                row["cov"] >= 99.9 and max(land) <= 0.5 and row["sep"] >= 10 and wall <= 60
    n = len(rows)
    found, fp, truth = sum(r["found"] for r in rows), sum(r["fp"] for r in rows), sum(r["n"] for r in rows)
    print("| **all %d** | %d/%d | %d | %.3f | %.3f | %.2f | %.2f (min %.2f) | max %.2f | min %.1f | mean %.1f |" % (
        n, found, truth, fp, found / truth, found / max(1, found + fp),
        sum(r["err"] * r["found"] for r in rows) / max(1, found), sum(r["cov"] for r in rows) / n,
        min(r["cov"] for r in rows), max(max(r["land"]) for r in rows), min(r["sep"] for r in rows),
        sum(r["wall"] for r in rows) / n))
    if a.check and not ok:
        print("FAIL: a seed missed a target (recall 1, precision >= 0.95, error <= 1 m, coverage 100 %, "
              "landing <= 0.5 m, separation >= 10 m, wall <= 60 s)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
