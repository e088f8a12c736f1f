#!/usr/bin/env python3
"""`kestrel gis import` and `gis export` under a kill -9 and careless use (issue 19, items 10, 12, 13).

usage: import_hardening_test.py KESTREL

- an import over an existing store, killed with SIGKILL at several moments, leaves the old store
  readable by `gis info` (the new one is built beside it and renamed over it);
- `gis import --db notes.txt` refuses to overwrite a file that is not a Kestrel store (exit 2);
- an import that finds no road is an error (exit 2, naming the file and what was expected);
- a 12,525 km road is kept with a warning;
- an export killed with SIGKILL leaves the previous GeoJSON or a complete one, never a truncated one;
- 20k roads import in well under the 2.0 s the quadratic store writer took (printed, not asserted).
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

kestrel = sys.argv[1]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


def grid_geojson(path, n_side):
    """A street grid of 2 * n_side * (n_side - 1) roads of one block each (about 100 m)."""
    feats = []
    d = 0.001
    for i in range(n_side):
        for j in range(n_side - 1):
            for k, (a, b) in enumerate((((i, j), (i, j + 1)), ((j, i), (j + 1, i)))):
                feats.append({"type": "Feature", "properties": {"id": f"r{i}_{j}_{k}", "lanes": 2},
                              "geometry": {"type": "LineString",
                                           "coordinates": [[15.5 + a[0] * d, 58.4 + a[1] * d],
                                                           [15.5 + b[0] * d, 58.4 + b[1] * d]]}})
    with open(path, "w") as f:
        json.dump({"type": "FeatureCollection", "features": feats}, f)
    return len(feats)


def run(*args):
    return subprocess.run([kestrel, *args], capture_output=True, text=True)


def info(db):
    r = run("gis", "info", "--db", db)
    return json.loads(r.stdout) if r.returncode == 0 else r.stderr


with tempfile.TemporaryDirectory() as d:
    small, big = os.path.join(d, "small.geojson"), os.path.join(d, "big.geojson")
    n_small = grid_geojson(small, 4)
    n_big = grid_geojson(big, 100)  # 19,800 roads
    db = os.path.join(d, "roads.sqlite")
    r = run("gis", "import", small, "--db", db)
    check(r.returncode == 0, f"small import: {r.stderr}")
    check(info(db).get("roads") == n_small, f"small store: {info(db)}")

    # Killed mid-import, at several moments: the old store is still there and whole.
    t0 = time.monotonic()
    r = run("gis", "import", big, "--db", os.path.join(d, "timing.sqlite"))
    full_s = time.monotonic() - t0
    check(r.returncode == 0 and json.loads(r.stdout)["roads"] == n_big, f"big import: {r.stdout} {r.stderr}")
    print(f"import of {n_big} roads: {full_s:.2f} s")
    for frac in (0.1, 0.3, 0.5, 0.7, 0.9):
        p = subprocess.Popen([kestrel, "gis", "import", big, "--db", db], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        time.sleep(full_s * frac)
        p.send_signal(signal.SIGKILL)
        p.wait()
        got = info(db)
        ok = isinstance(got, dict) and got.get("roads") in (n_small, n_big)
        check(ok, f"killed at {frac:.0%} of the import: gis info says {got}")
        if ok and got["roads"] == n_big:  # it finished before the kill: start again from the small one
            run("gis", "import", small, "--db", db)
    leftovers = [f for f in os.listdir(d) if ".tmp-" in f]
    print(f"temporary files left by the last kill: {leftovers}")
    r = run("gis", "import", small, "--db", db)  # the next import removes a dead run's temporaries
    check(r.returncode == 0 and not [f for f in os.listdir(d) if ".tmp-" in f],
          f"temporaries of killed imports removed: {os.listdir(d)}")

    # Not a Kestrel store: never overwritten.
    notes = os.path.join(d, "notes.txt")
    with open(notes, "w") as f:
        f.write("my notes\n")
    r = run("gis", "import", small, "--db", notes)
    check(r.returncode == 2 and "notes.txt: exists and is not a Kestrel road network store" in r.stderr,
          f"--db notes.txt: {r.returncode} {r.stderr}")
    check(open(notes).read() == "my notes\n", "notes.txt kept")

    # No road at all: an error naming the file.
    empty = os.path.join(d, "feature.geojson")
    with open(empty, "w") as f:
        f.write('{"type":"Feature"}')
    r = run("gis", "import", empty, "--db", os.path.join(d, "empty.sqlite"))
    check(r.returncode == 2 and "feature.geojson: no road found (expected GeoJSON LineString" in r.stderr,
          f"no road: {r.returncode} {r.stderr}")
    check(not os.path.exists(os.path.join(d, "empty.sqlite")), "no store written for no road")

    # An absurdly long road: kept, with a warning.
    long_road = os.path.join(d, "long.geojson")
    with open(long_road, "w") as f:
        json.dump({"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {"id": "far"},
             "geometry": {"type": "LineString", "coordinates": [[15.5, 58.4], [-100.0, 40.0]]}}]}, f)
    r = run("gis", "import", long_road, "--db", os.path.join(d, "long.sqlite"))
    check(r.returncode == 0 and "road far:" in r.stderr and "km long (over 1000 km): check its coordinates" in r.stderr,
          f"long road: {r.returncode} {r.stderr}")

    # Export killed at several moments: the previous file or a complete new one.
    out = os.path.join(d, "out.geojson")
    with open(out, "w") as f:
        f.write('{"type":"FeatureCollection","features":[]}\n')
    big_db = os.path.join(d, "timing.sqlite")
    t0 = time.monotonic()
    r = run("gis", "export", "--db", big_db, "--geojson", os.path.join(d, "whole.geojson"))
    export_s = time.monotonic() - t0
    check(r.returncode == 0, f"export: {r.stderr}")
    for frac in (0.2, 0.5, 0.8, 0.95):
        p = subprocess.Popen([kestrel, "gis", "export", "--db", big_db, "--geojson", out])
        time.sleep(export_s * frac)
        p.send_signal(signal.SIGKILL)
        p.wait()
        try:
            n = len(json.load(open(out))["features"])
            check(n in (0, n_big) or n > n_big, f"export killed at {frac:.0%}: {n} features")
        except ValueError as e:
            check(False, f"export killed at {frac:.0%} left a truncated GeoJSON: {e}")

print(f"{len(failures)} failed" if failures else "0 failed")
sys.exit(1 if failures else 0)
