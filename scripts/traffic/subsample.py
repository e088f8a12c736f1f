#!/usr/bin/env python3
"""Thin a tracks CSV (t,track_id,lat,lon,...) to at most one row per PERIOD seconds per track: the same
degraded tracks as a slower tracker would give them (the first row of each track, then each row at
least PERIOD after the last one kept). Works on matched CSVs too (time and track id first).

usage: subsample.py IN.csv OUT.csv PERIOD_S
"""
import csv
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, dst, period = sys.argv[1], sys.argv[2], float(sys.argv[3])
    next_t = {}
    with open(src, newline="") as f, open(dst, "w", newline="") as g:
        rows, out = csv.reader(f), csv.writer(g)
        out.writerow(next(rows))
        for row in rows:
            t, track = float(row[0]), row[1]
            if track not in next_t or t >= next_t[track] - 1e-9:
                out.writerow(row)
                next_t[track] = t + period


if __name__ == "__main__":
    main()
