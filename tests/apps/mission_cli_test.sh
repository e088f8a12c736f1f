#!/usr/bin/env bash
# `kestrel mission run` end to end: the one-UAV lawnmower over the built-in area, then a
# QGroundControl survey area (the no-argument search-and-rescue run: tests/tasks/sar_cli_test.py).
set -euo pipefail
kestrel="$1"; data="$2"
out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT
area=58.40000,15.52000,58.40144,15.52412  # tasks::default_area()
fail() { echo "FAIL: $*" >&2; exit 1; }

"$kestrel" mission run --area "$area" --out "$out/default" > "$out/stdout.txt" || fail "default mission exited $?"
grep -q "mission complete" "$out/stdout.txt" || fail "no completion line: $(cat "$out/stdout.txt")"
for f in trace.jsonl telemetry.csv summary.json flight.png; do
  [ -s "$out/default/$f" ] || fail "missing $f"
done
head -1 "$out/default/telemetry.csv" | grep -q '^t,lat,lon,alt_m,vn,ve,vd,' || fail "telemetry header"
# PNG signature.
[ "$(head -c 8 "$out/default/flight.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "flight.png is not a PNG"
# Modes entered in order, from the trace.
python3 - "$out/default" <<'PY'
import json, sys
d = sys.argv[1]
entered = [s for line in open(d + "/trace.jsonl") for s in json.loads(line)["entered"]]
want = ["takeoff", "transit", "scan", "return", "land"]
seen = [s for s in entered if s in want]
assert seen == want, f"modes {seen}"
last = json.loads(open(d + "/trace.jsonl").readlines()[-1])
assert "landed" in last["entered"] and last.get("finished") is True, last
s = json.load(open(d + "/summary.json"))
assert s["landed"] and s["finished"], s
assert s["landing_error_m"] < 0.5, s
assert s["coverage"] > 0.98, s
rows = open(d + "/telemetry.csv").read().splitlines()
assert float(rows[-1].split(",")[3]) == 0.0, rows[-1]
PY

"$kestrel" mission run --area "$data/plans/mavsdk_qgroundcontrol_sample_with_survey.plan" --alt 20 \
  --out "$out/plan" > /dev/null || fail "survey-plan mission exited $?"
python3 -c "import json,sys; s=json.load(open('$out/plan/summary.json')); assert s['landed'] and s['coverage']>0.98, s"

# Execution monitoring: the standard rules hold on the default mission; a rules file's rule that the
# climb breaks is reported in summary.json and on stdout; a rule that does not parse is a usage/input
# error naming file:line:col, and nothing is flown.
grep -q "monitor    4 rules, no violation" "$out/stdout.txt" || fail "standard monitors: $(grep monitor "$out/stdout.txt")"
printf '# mission rules\n\nbelow_25: always state.alt_m < 25\n' > "$out/rules.txt"
"$kestrel" mission run --area "$area" --no-default-monitors --monitors "$out/rules.txt" --out "$out/mon" > "$out/mon.txt" || fail "monitored mission exited $?"
grep -q "monitor    1 violation: below_25 at" "$out/mon.txt" || fail "violation line: $(grep monitor "$out/mon.txt")"
python3 -c "import json; s=json.load(open('$out/mon/summary.json')); v=s['monitor_violations']; assert len(v)==1 and v[0]['rule']=='below_25' and 10<v[0]['t_s']<40, v; assert [m['rule'] for m in s['monitors']]==['below_25'], s['monitors']"
printf 'ok: always true\nbroken: always (state.alt_m > )\n' > "$out/bad.txt"
set +e
"$kestrel" mission run --area "$area" --monitors "$out/bad.txt" --out "$out/bad" > /dev/null 2> "$out/bad_err.txt"; rc=$?
set -e
[ "$rc" = 2 ] || fail "bad rule: exit $rc"
grep -q "bad.txt:2:31: monitor rule 'broken': expected a signal name or a number" "$out/bad_err.txt" || fail "bad rule message: $(cat "$out/bad_err.txt")"
[ ! -e "$out/bad/summary.json" ] || fail "a mission with a broken rule was flown"

# Quiet when stdout is not a terminal: no progress escape codes on stderr.
"$kestrel" mission run --area "$area" --out "$out/quiet" > /dev/null 2> "$out/stderr.txt" || fail "quiet run"
[ ! -s "$out/stderr.txt" ] || fail "stderr not empty when not on a terminal: $(cat "$out/stderr.txt")"
echo "1 passed, 0 failed"
