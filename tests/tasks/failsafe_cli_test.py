#!/usr/bin/env python3
"""`kestrel mission run` with failsafes, resume and building inspection (issue 15), as a user runs it.

- `--fault battery:24@90`: the chart returns early; exit 1, "mission ended early (failsafe): battery
  low", summary.json "ended": "failsafe" with the reason and the event, the reaction in trace.jsonl,
  and a resume.json;
- `--resume` of that folder flies the rest: exit 0, coverage_all_runs 1.0 although this run alone
  covers less; resuming the finished run is exit 2 ("nothing left to fly");
- a bad --fault or --resume is exit 2 and creates no output folder;
- `--building WAY --osm FILE` inspects the fixture's building: exit 0, facade_coverage 1.0; a way that
  is not a building is exit 2 naming it; the StructureScan sample reports facade coverage too.

usage: failsafe_cli_test.py KESTREL_BINARY SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def run(args):
    return subprocess.run(args, capture_output=True, text=True, timeout=300)


def summary(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        return json.load(f)


def main():
    kestrel, src = sys.argv[1], sys.argv[2]
    data = os.path.join(src, "tests", "tasks", "data")
    with tempfile.TemporaryDirectory() as tmp:
        first, second, third = (os.path.join(tmp, n) for n in ("first", "second", "third"))
        r = run([kestrel, "mission", "run", "--fault", "battery:24@90", "--out", first])
        if r.returncode != 1:
            fail(f"a failsafe return must exit 1, got {r.returncode}: {r.stdout}{r.stderr}")
        if "mission ended early (failsafe): battery low" not in r.stdout or "mission complete" in r.stdout:
            fail("the summary line must say why the mission ended: " + r.stdout)
        s = summary(first)
        if s["ended"] != "failsafe" or not s["end_reason"].startswith("battery low"):
            fail(f"summary.json: ended/end_reason {s['ended']!r} {s['end_reason']!r}")
        if [e["event"] for e in s["failsafe_events"]] != ["battery.low"]:
            fail(f"summary.json failsafe_events {s['failsafe_events']}")
        if not s["landed"] or s["coverage"] > 0.8:
            fail(f"landed {s['landed']}, coverage {s['coverage']}")
        with open(os.path.join(first, "trace.jsonl")) as f:
            trace = [json.loads(line) for line in f]
        taken = [t for t in trace if t.get("event") == "battery.low"]
        if not taken or "fs_battery_return" not in taken[0]["entered"]:
            fail("trace.jsonl: no macrostep on battery.low entering fs_battery_return")
        if not os.path.exists(os.path.join(first, "resume.json")):
            fail("no resume.json in the run folder")

        r = run([kestrel, "mission", "run", "--resume", first, "--out", second])
        if r.returncode != 0:
            fail(f"--resume must fly the rest (exit 0), got {r.returncode}: {r.stdout}{r.stderr}")
        s2 = summary(second)
        if s2["coverage_all_runs"] < 0.999 or s2["coverage"] > 0.95:
            fail(f"resume: coverage {s2['coverage']}, all runs {s2['coverage_all_runs']}")
        r = run([kestrel, "mission", "run", "--resume", second, "--out", third])
        if r.returncode != 2 or "nothing left to fly" not in r.stderr or os.path.exists(third):
            fail(f"resuming a finished mission: exit {r.returncode}, {r.stderr}")

        for bad, words in ((["--fault", "gps-off@5-2"], "the end must come after the start"),
                           (["--resume", os.path.join(tmp, "nowhere")], "resume.json"),
                           (["--resume", first, "--alt", "40"], "cannot be combined with --resume")):
            out = os.path.join(tmp, "bad")
            r = run([kestrel, "mission", "run", *bad, "--out", out])
            if r.returncode != 2 or words not in r.stderr or os.path.exists(out):
                fail(f"{bad}: exit {r.returncode}, stderr {r.stderr!r}")

        building = os.path.join(tmp, "building")
        r = run([kestrel, "mission", "run", "--building", "100", "--osm", os.path.join(data, "building.osm"),
                 "--out", building])
        if r.returncode != 0:
            fail(f"--building: exit {r.returncode}: {r.stdout}{r.stderr}")
        fc = summary(building)["facade_coverage"]
        if fc["fraction"] < 0.99 or len(fc["per_facade"]) != 4:
            fail(f"--building: facade coverage {fc}")
        r = run([kestrel, "mission", "run", "--building", "200", "--osm", os.path.join(data, "building.osm"),
                 "--out", os.path.join(tmp, "road")])
        if r.returncode != 2 or "way 200: expected a building" not in r.stderr:
            fail(f"--building of a road: exit {r.returncode}, {r.stderr!r}")

        plan = os.path.join(src, "..", "shared", "data", "plans", "mavsdk_qgroundcontrol_sample_with_structured_scan.plan")
        if not os.path.exists(plan):
            fail(f"the shared sample {plan} is missing")
        structure = os.path.join(tmp, "structure")
        r = run([kestrel, "mission", "run", "--plan", plan, "--out", structure])
        if r.returncode != 0 or summary(structure)["facade_coverage"]["fraction"] < 0.99:
            fail(f"structure scan plan: exit {r.returncode}, {r.stdout}")
    print("ok")


if __name__ == "__main__":
    main()
