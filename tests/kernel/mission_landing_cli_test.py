#!/usr/bin/env python3
"""`kestrel mission run --landing marker`: the missions land on their pads' markers by vision (rendered
camera frames, the marker detector, the chart's marker_land()) and report landing_error_m, the true
distance from the pad's centre, within 0.1 m — the default search-and-rescue mission (each UAV on its
own pad) and the single-UAV push-button mission (--home); a bad --landing value exits 2 naming it."""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

kestrel = sys.argv[1]
MARK = "vision-based, on the pad marker"


def run(args, out):
    p = subprocess.run([kestrel, "mission", "run", "--landing", "marker", "--out", str(out)] + args,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    return p


with tempfile.TemporaryDirectory() as tmp:
    # Search and rescue (the default run): two UAVs, each lands on its pad's marker.
    out = Path(tmp) / "sar"
    p = run([], out)
    assert "all landed" in p.stdout, p.stdout
    summary = json.loads((out / "summary.json").read_text())
    for u in summary["uavs"]:
        assert u["landed"], u
        assert "failsafe" not in u["modes_visited"], u["modes_visited"]
        assert 0 <= u["landing_error_m"] < 0.1, u
        trace = (out / f"trace_uav{u['id']}.jsonl").read_text()
        assert MARK in trace, "the land state did not take the marker branch"
        print(f"uav {u['id']}: landing_error_m {u['landing_error_m']}")

    # The push-button mission over the default area from its default home.
    out = Path(tmp) / "push"
    p = run(["--home", "58.399641,15.52206"], out)
    assert "mission complete: landed" in p.stdout, p.stdout
    assert "on the pad's marker" in p.stdout and "failsafe" not in p.stdout, p.stdout
    err = json.loads((out / "summary.json").read_text())["landing_error_m"]
    assert 0 <= err < 0.1, f"landing_error_m {err}"
    assert MARK in (out / "trace.jsonl").read_text()
    print(f"push-button: landing_error_m {err}")

    bad = subprocess.run([kestrel, "mission", "run", "--landing", "pad", "--out", str(Path(tmp) / "bad")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2, (bad.returncode, bad.stderr)
    assert "--landing" in bad.stderr and "'home' or 'marker'" in bad.stderr, bad.stderr
print("ok")
