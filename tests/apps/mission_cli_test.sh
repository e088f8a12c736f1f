#!/usr/bin/env bash
# `kestrel mission run` end to end: default mission, then a QGroundControl survey area.
set -euo pipefail
kestrel="$1"; data="$2"
out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$kestrel" mission run --out "$out/default" > "$out/stdout.txt" || fail "default mission exited $?"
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

# Quiet when stdout is not a terminal: no progress escape codes on stderr.
"$kestrel" mission run --out "$out/quiet" > /dev/null 2> "$out/stderr.txt" || fail "quiet run"
[ ! -s "$out/stderr.txt" ] || fail "stderr not empty when not on a terminal: $(cat "$out/stderr.txt")"
echo "1 passed, 0 failed"
