#!/usr/bin/env python3
"""Score Kestrel's traffic events against SUMO ground truth.

  score.py --truth truth.jsonl --events events.jsonl --tracks-map tracks_map.csv [--tolerance 2] [--json]

Each predicted car is mapped to the SUMO vehicle most of its tracks belong to. A predicted event matches a
true one of the same type with the same cars and ids (road / crossing / direction) and every time within
the tolerance (t, or both t_start and t_end); matching is one-to-one, closest first. Prints precision,
recall and F1 per event type and the mean absolute time error of the matches."""
import argparse
import collections
import csv
import json
import sys

KEYS = {
    "overtake": (("overtaker", "overtaken"), ("road",)),
    "turn": (("car",), ("crossing", "direction")),
    "enter_crossing": (("car",), ("crossing",)),
    "leave_crossing": (("car",), ("crossing",)),
    "reckless_overtake": (("overtaker", "overtaken"), ("road", "reason")),
    "stop_at_crossing": (("car",), ("crossing",)),
    "speeding": (("car",), ("road",)),
}


def load_jsonl(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def vehicle_of(car, track_vehicle):
    if not isinstance(car, dict):
        return car
    votes = collections.Counter(track_vehicle.get(t) for t in car.get("tracks", []))
    return votes.most_common(1)[0][0] if votes else None


def times(e):
    return [e[k] for k in ("t", "t_start", "t_end") if k in e]


def score(truth, events, track_vehicle, tol):
    result = {}
    for typ, (cars, ids) in KEYS.items():
        gt = [e for e in truth if e["type"] == typ]
        pr = [e for e in events if e["type"] == typ]
        key = lambda e, m: tuple(m(e[c]) for c in cars) + tuple(e[i] for i in ids)  # noqa: E731
        gt_by = collections.defaultdict(list)
        for i, e in enumerate(gt):
            gt_by[key(e, lambda c: c)].append(i)
        cands = []
        for j, e in enumerate(pr):
            for i in gt_by.get(key(e, lambda c: vehicle_of(c, track_vehicle)), []):
                errs = [abs(a - b) for a, b in zip(times(e), times(gt[i]))]
                if max(errs) <= tol:
                    cands.append((max(errs), sum(errs) / len(errs), i, j))
        cands.sort()
        used_g, used_p, errs = set(), set(), []
        for _, mean_err, i, j in cands:
            if i in used_g or j in used_p:
                continue
            used_g.add(i)
            used_p.add(j)
            errs.append(mean_err)
        tp = len(used_g)
        p = tp / len(pr) if pr else (1.0 if not gt else 0.0)
        r = tp / len(gt) if gt else (1.0 if not pr else 0.0)
        f1 = 2 * p * r / (p + r) if p + r else 0.0
        result[typ] = {"truth": len(gt), "predicted": len(pr), "matched": tp, "precision": round(p, 4),
                       "recall": round(r, 4), "f1": round(f1, 4),
                       "mean_time_error_s": round(sum(errs) / len(errs), 3) if errs else None}
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--events", required=True)
    ap.add_argument("--tracks-map", required=True)
    ap.add_argument("--tolerance", type=float, default=2.0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with open(a.tracks_map) as f:
        track_vehicle = {row["track_id"]: row["vehicle"] for row in csv.DictReader(f)}
    res = score(load_jsonl(a.truth), load_jsonl(a.events), track_vehicle, a.tolerance)
    if a.json:
        print(json.dumps(res))
        return
    print(f"{'type':16} {'truth':>6} {'pred':>6} {'match':>6} {'P':>7} {'R':>7} {'F1':>7} {'|dt| s':>7}")
    for typ, r in res.items():
        dt = "-" if r["mean_time_error_s"] is None else f"{r['mean_time_error_s']:.2f}"
        print(f"{typ:16} {r['truth']:6} {r['predicted']:6} {r['matched']:6} {r['precision']:7.3f} "
              f"{r['recall']:7.3f} {r['f1']:7.3f} {dt:>7}")


if __name__ == "__main__":
    sys.exit(main())
