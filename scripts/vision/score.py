#!/usr/bin/python3
"""Score `kestrel vision detect` output against VOC XML boxes: per-class precision, recall and F1 at
IoU >= 0.3 (matching in scripts/vision/voc_eval.py: greedy by score, DontCare regions ignored).

Usage: score.py DETECTIONS.jsonl ANNOTATIONS_DIR [--iou 0.3] [--min person=0.8 --min car=0.85 ...] [--subset]
Prints one line per class and a JSON summary; exit 1 when a --min floor is not reached, 2 on bad input.
Every image of DETECTIONS.jsonl must have ANNOTATIONS_DIR/NAME.xml; every XML there must be scored
unless --subset.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voc_eval import CLASSES, read_voc, match_f1  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("detections")
    ap.add_argument("annotations")
    ap.add_argument("--iou", type=float, default=0.3)
    ap.add_argument("--min", action="append", default=[], help="CLASS=F1 floor")
    ap.add_argument("--subset", action="store_true", help="score only the images in DETECTIONS.jsonl (a split"
                    " of a folder holding more annotations, e.g. HIT-UAV val inside hit-uav-trainval)")
    a = ap.parse_args()
    seen = {}
    with open(a.detections) as f:
        for n, line in enumerate(f, 1):
            try:
                rec = json.loads(line)
                dets = [(d["class"], float(d["score"]), tuple(float(v) for v in d["box"])) for d in rec["detections"]]
                seen[os.path.splitext(rec["image"])[0]] = dets
            except (ValueError, KeyError, TypeError) as e:
                print(f"{a.detections}:{n}: expected a detections JSON line ({e})", file=sys.stderr)
                return 2
    xmls = sorted(x[:-4] for x in os.listdir(a.annotations) if x.endswith(".xml"))
    missing = [] if a.subset else [x for x in xmls if x not in seen]
    if missing:
        print(f"{a.detections}: no line for {len(missing)} annotated images, e.g. {missing[0]}", file=sys.stderr)
        return 2
    stats = {c: [0, 0, 0] for c in CLASSES}  # tp, fp, n_gt
    for name, dets in seen.items():
        path = os.path.join(a.annotations, name + ".xml")
        if not os.path.exists(path):
            print(f"{path}: missing annotation for {name}", file=sys.stderr)
            return 2
        boxes, dontcare = read_voc(path)
        for ci, c in enumerate(CLASSES):
            g = [tuple(b) for (cc, *b) in boxes if cc == ci]
            d = [(s, b) for (cl, s, b) in dets if cl == c]
            lab = match_f1(d, g, dontcare, a.iou)
            stats[c][0] += sum(ok for _, ok in lab)
            stats[c][1] += sum(1 - ok for _, ok in lab)
            stats[c][2] += len(g)
    summary = {"images": len(seen), "iou": a.iou}
    for c, (tp, fp, ng) in stats.items():
        p = tp / (tp + fp) if tp + fp else 0.0
        r = tp / ng if ng else 0.0
        f1 = 2 * tp / (2 * tp + fp + (ng - tp)) if ng + tp + fp else 0.0
        summary[c] = {"tp": tp, "fp": fp, "fn": ng - tp, "precision": round(p, 4), "recall": round(r, 4),
                      "f1": round(f1, 4)}
        print(f"{c:8s} gt {ng:4d}  tp {tp:4d}  fp {fp:4d}  precision {p:.3f}  recall {r:.3f}  F1 {f1:.3f}")
    print(json.dumps(summary, sort_keys=True))
    failed = False
    for m in a.min:
        c, v = m.split("=")
        if summary[c]["f1"] < float(v):
            print(f"{c} F1 {summary[c]['f1']:.3f} is below the floor {v}", file=sys.stderr)
            failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
