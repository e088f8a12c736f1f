#!/usr/bin/env python3
"""`kestrel mission run --plan` and `kestrel mission plan` on the shared QGroundControl samples and on
bad plans (issue 15).

- every sample in ../shared/data/plans is flown (exit 0, landed, summary.json names the path kind);
- each bad fixture in tests/tasks/data gives exit status 2, a message naming the file, the item (or
  line:column) and what was expected, and no output folder;
- `mission plan --plan SAMPLE --out X` twice gives the same bytes, and a plan written from an area
  is flown.

usage: plan_cli_test.py KESTREL_BINARY SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile

BAD = {
    "missing_polygon.plan": ["mission.items[1]", "expected the key \"polygon\""],
    "unknown_item.plan": ["mission.items[3]", "unsupported command 177"],
    "out_of_range_coordinates.plan": ["mission.items[1].params[4..5]", "latitude in [-90, 90]"],
    "nan_coordinates.plan": [":47:21:", "invalid JSON"],
    "bad_json.plan": [":14:15:", "invalid JSON"],
    "exclusion_crossed.plan": ["geoFence", "enters exclusion zone 0"],
}
KINDS = {
    "mavsdk_qgroundcontrol_sample.plan": "waypoints",
    "mavsdk_qgroundcontrol_sample_with_survey.plan": "survey",
    "mavsdk_qgroundcontrol_sample_with_structured_scan.plan": "structure",
}


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def run(args):
    return subprocess.run(args, capture_output=True, text=True, timeout=300)


def main():
    kestrel, src = sys.argv[1], sys.argv[2]
    plans = os.path.join(src, "..", "shared", "data", "plans")
    data = os.path.join(src, "tests", "tasks", "data")
    with tempfile.TemporaryDirectory() as tmp:
        for name, expected in BAD.items():
            out = os.path.join(tmp, "bad-" + name)
            r = run([kestrel, "mission", "run", "--plan", os.path.join(data, name), "--out", out])
            if r.returncode != 2:
                fail("%s: exit %d, expected 2 (%s %s)" % (name, r.returncode, r.stdout, r.stderr))
            for part in [name] + expected:
                if part not in r.stderr:
                    fail("%s: the message lacks %r: %s" % (name, part, r.stderr))
            if os.path.exists(out):
                fail("%s: an output folder was created for a refused plan" % name)

        for name, kind in KINDS.items():
            out = os.path.join(tmp, "run-" + name)
            r = run([kestrel, "mission", "run", "--plan", os.path.join(plans, name), "--out", out])
            if r.returncode != 0:
                fail("%s: exit %d (%s %s)" % (name, r.returncode, r.stdout, r.stderr))
            with open(os.path.join(out, "summary.json")) as f:
                s = json.load(f)
            if not s.get("landed") or s.get("path_kind") != kind:
                fail("%s: summary %s" % (name, json.dumps(s)[:400]))

            a, b = os.path.join(tmp, "a-" + name), os.path.join(tmp, "b-" + name)
            for target in (a, b):
                r = run([kestrel, "mission", "plan", "--plan", os.path.join(plans, name), "--out", target])
                if r.returncode != 0:
                    fail("plan %s: exit %d %s" % (name, r.returncode, r.stderr))
            if open(a, "rb").read() != open(b, "rb").read():
                fail("%s: writing the plan twice gave different bytes" % name)
            r = run([kestrel, "mission", "plan", "--plan", a, "--out", b])
            if r.returncode != 0 or open(a, "rb").read() != open(b, "rb").read():
                fail("%s: a written plan, read and written again, changed" % name)

        written = os.path.join(tmp, "area.plan")
        r = run([kestrel, "mission", "plan", "--area", "58.40,15.52,58.4009,15.5235", "--alt", "25", "--turnaround", "5",
                 "--out", written])
        if r.returncode != 0:
            fail("plan --area: %s" % r.stderr)
        with open(written) as f:
            p = json.load(f)
        for key in ("fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"):
            if key not in p:
                fail("the written plan lacks %s" % key)
        survey = p["mission"]["items"][1]
        if survey["complexItemType"] != "survey" or survey["TransectStyleComplexItem"]["CameraCalc"]["DistanceToSurface"] != 25:
            fail("the written survey is not at 25 m: %s" % json.dumps(survey)[:300])
        out = os.path.join(tmp, "run-area")
        r = run([kestrel, "mission", "run", "--plan", written, "--out", out])
        if r.returncode != 0:
            fail("flying the written plan: %s %s" % (r.stdout, r.stderr))
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        if s["coverage"] < 0.95:
            fail("the written plan covered only %.3f of its area" % s["coverage"])
    print("ok")


if __name__ == "__main__":
    main()
