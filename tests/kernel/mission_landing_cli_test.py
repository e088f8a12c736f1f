#!/usr/bin/env python3
"""`kestrel mission run --landing marker`: the push-button mission lands on the pad's marker by vision
(rendered camera frames, the marker detector, marker_land()) and reports landing_error_m, the true
distance from the pad's centre, within 0.1 m; a bad --landing value exits 2 naming the option."""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

kestrel = sys.argv[1]
with tempfile.TemporaryDirectory() as tmp:
    out = Path(tmp) / "run"
    p = subprocess.run([kestrel, "mission", "run", "--landing", "marker", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "mission complete: landed" in p.stdout, p.stdout
    assert "on the pad's marker" in p.stdout, p.stdout
    assert "failsafe" not in p.stdout, "the marker landing failed over to the failsafe:\n" + p.stdout
    summary = json.loads((out / "summary.json").read_text())
    err = summary["landing_error_m"]
    assert 0 <= err < 0.1, f"landing_error_m {err}"
    trace = (out / "trace.jsonl").read_text()
    assert "vision-based, on the pad marker" in trace, "the land state did not take the marker branch"
    print(f"landing_error_m {err}")

    bad = subprocess.run([kestrel, "mission", "run", "--landing", "pad", "--out", str(Path(tmp) / "bad")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2, (bad.returncode, bad.stderr)
    assert "--landing" in bad.stderr and "'home' or 'marker'" in bad.stderr, bad.stderr
print("ok")
