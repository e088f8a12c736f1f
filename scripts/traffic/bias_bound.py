#!/usr/bin/env python3
"""What the per-track bias alone costs: the F1 of an ideal estimator that knows every vehicle's exact
position (SUMO's), its true road and direction, but sees each position shifted by the constant bias of
the track that observed it (degrade.py's per-track bias; in a tracker gap, the last track's).

  bias_bound.py SCENARIO_DIR [--tolerance 2]

SCENARIO_DIR is a scenario.py output (net.net.xml, routes.rou.xml, fcd.xml, truth.jsonl, tracks.csv,
tracks_map.csv, tracks_bias.csv). The ideal estimator's overtakes are the ground truth's own definition
(truth.overtakes) applied to the biased positions, so every difference from the truth is the bias's:
no noise, no outliers, no map matching, no filter lag. Prints the overtake precision, recall and F1 as
score.py computes them."""
import argparse
import bisect
import collections
import csv
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenario  # noqa: E402
import score  # noqa: E402
import truth  # noqa: E402


def track_spans(d):
    """{vehicle: sorted [(t_first, bias_e, bias_n)]} of its tracks."""
    with open(os.path.join(d, "tracks_map.csv")) as f:
        veh = {r["track_id"]: r["vehicle"] for r in csv.DictReader(f)}
    with open(os.path.join(d, "tracks_bias.csv")) as f:
        bias = {r["track_id"]: (float(r["bias_east_m"]), float(r["bias_north_m"])) for r in csv.DictReader(f)}
    first = {}
    with open(os.path.join(d, "tracks.csv")) as f:
        next(f)
        for line in f:
            t, tid, _ = line.split(",", 2)
            t = float(t)
            if tid not in first or t < first[tid]:
                first[tid] = t
    spans = collections.defaultdict(list)
    for tid, t0 in first.items():
        spans[veh[tid]].append((t0, *bias[tid]))
    for v in spans.values():
        v.sort()
    return spans


def biased_states(states, spans, net, one_bias=False):
    out = {}
    for vid, st in states.items():
        sp = spans.get(vid)
        if not sp:
            continue
        starts = [s[0] for s in sp]
        new = []
        for s in st:
            k = 0 if one_bias else max(0, bisect.bisect_right(starts, s["t"] + 1e-9) - 1)
            bx, by = sp[k][1], sp[k][2]
            b = dict(s)
            b["x"], b["y"] = s["x"] + bx, s["y"] + by
            if s["road"] is not None:
                b["s"] = net.project(s["road"], b["x"], b["y"])[0]
            new.append(b)
        out[vid] = new
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--tolerance", type=float, default=2.0)
    ap.add_argument("--one-bias-per-vehicle", action="store_true",
                    help="every position of a vehicle carries its first track's bias (an estimator that "
                         "carries the along-road position across tracker losses without a jump)")
    ap.add_argument("--events", help="also write the ideal estimator's overtakes here (JSON lines)")
    a = ap.parse_args()
    net = scenario.Net(os.path.join(a.dir, "net.net.xml"))
    states = truth.read_fcd(os.path.join(a.dir, "fcd.xml"), os.path.join(a.dir, "routes.rou.xml"), net)
    gt = score.load_jsonl(os.path.join(a.dir, "truth.jsonl"))
    ideal = truth.overtakes(biased_states(states, track_spans(a.dir), net, a.one_bias_per_vehicle))
    if a.events:
        with open(a.events, "w") as f:
            for e in ideal:
                f.write(json.dumps(e) + "\n")
    res = score.score([e for e in gt if e["type"] == "overtake"], ideal, {}, a.tolerance)["overtake"]
    print(json.dumps({"ideal_estimator_with_track_bias": res}))


if __name__ == "__main__":
    sys.exit(main())
