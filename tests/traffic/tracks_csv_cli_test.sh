#!/usr/bin/env bash
# The tracks CSV as both commands read it (one reader, gis/src/tracks_csv.cpp): the same bad file gets
# the same error (file:line:column, exit 2) from `kestrel gis match` and `kestrel traffic`; a byte-order
# mark is accepted; a time or coordinate out of range is an error naming its line, not a silent drop of
# the rest of the track; a 10-million-column header is refused at its 257th column without taking the
# memory of its fields; a failed or killed `traffic --events` run leaves no events file that looks
# complete (the events grow in OUT.partial and are renamed to OUT at the end).
# usage: tracks_csv_cli_test.sh KESTREL DATA_DIR WORK_DIR
set -u
kestrel=$1 data=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
roads=$data/road.geojson
fail() { echo "FAIL: $*"; exit 1; }

# --- one reader, one error -------------------------------------------------------------------------
head_row='t,track_id,lat,lon'
printf '%s\n0.0,1,58.4108,15.6214\n1e300,1,58.4108,15.6215\n2.0,1,58.4108,15.6216\n' "$head_row" > "$work/t1e300.csv"
printf '%s\n0.0,1,91,15.6214\n' "$head_row" > "$work/lat91.csv"
printf '%s\n0.0,1,58.4108,15.6214\n0.5,1,58.4108,15.6215\n0.5,1,58.4108,15.6216\n' "$head_row" > "$work/duplicate.csv"
printf '%s\n0.0,1,58.4108,15.6214\n0.5,1,58.4108,15.6215\n0.2,1,58.4108,15.6216\n' "$head_row" > "$work/backwards.csv"
printf '%s\n0.0,"1,58.4108,15.6214\n' "$head_row" > "$work/quote.csv"
printf 't,track,lat,lon\n0.0,1,58.4108,15.6214\n' > "$work/no_track_id.csv"
printf '%s\n0.0,%s,58.4108,15.6214\n' "$head_row" "$(head -c 70000 /dev/zero | tr '\0' x)" > "$work/long_line.csv"
{ printf 't,track_id,lat,lon'; head -c 20000000 /dev/zero | tr '\0' ',' | sed 's/,/,c/g'; printf '\n'; } > "$work/wide_header.csv"
cp "$data/bad_tracks.csv" "$work/nan.csv"
declare -A want=(
  [nan]='nan.csv:3:7: lat: expected a finite number, found .NaN.'
  [t1e300]='t1e300.csv:3:1: t: expected a time in seconds within \+-1e10, found .1e300.'
  [lat91]='lat91.csv:2:7: lat: expected a latitude in \[-90, 90\], found .91.'
  [duplicate]='duplicate.csv:4:1: t: duplicate row for track .1. at t=0.5'
  [backwards]='backwards.csv:4:1: t: time goes backwards within track .1. \(t=0.2 after 0.5\)'
  [quote]='quote.csv:2:5: unterminated quoted field'
  [no_track_id]="no_track_id.csv:1: header: expected a column 'track_id'"
  [long_line]='long_line.csv:2:65537: expected a line of at most 65536 bytes'
  [wide_header]='wide_header.csv:1:[0-9]+: expected at most 256 columns'
)
for name in "${!want[@]}"; do
  f=$work/$name.csv
  /usr/bin/time -f '%M' -o "$work/$name.rss" "$kestrel" gis match --roads "$roads" --tracks "$f" --out "$work/$name.matched.csv" \
    > /dev/null 2> "$work/$name.gis.err"
  rc_gis=$?
  "$kestrel" traffic --roads "$roads" --tracks "$f" > /dev/null 2> "$work/$name.traffic.err"
  rc_traffic=$?
  [ "$rc_gis" = 2 ] || fail "$name: gis match exited $rc_gis: $(cat "$work/$name.gis.err")"
  [ "$rc_traffic" = 2 ] || fail "$name: traffic exited $rc_traffic: $(cat "$work/$name.traffic.err")"
  gis_msg=$(sed 's/^kestrel gis: //' "$work/$name.gis.err")
  traffic_msg=$(sed 's/^kestrel traffic: //' "$work/$name.traffic.err")
  [ "$gis_msg" = "$traffic_msg" ] || fail "$name: the commands differ: gis '$gis_msg' traffic '$traffic_msg'"
  grep -Eq "${want[$name]}" <<< "$traffic_msg" || fail "$name: message '$traffic_msg' is not '${want[$name]}'"
done
# The 20 MB header line is read (the file is in memory once) but not split into 10 million fields: the
# old readers took 619 MB here.
rss_kib=$(tail -1 "$work/wide_header.rss")
[ "$rss_kib" -lt 200000 ] || fail "a 10-million-column header took $rss_kib KiB"

# --- a byte-order mark is accepted: the same events as without it ----------------------------------
"$kestrel" traffic --roads "$roads" --tracks "$data/overtake_tracks.csv" > "$work/plain.jsonl" 2> /dev/null ||
  fail "plain tracks exited $?"
{ printf '\xef\xbb\xbf'; cat "$data/overtake_tracks.csv"; } > "$work/bom.csv"
"$kestrel" traffic --roads "$roads" --tracks "$work/bom.csv" > "$work/bom.jsonl" 2> "$work/bom.err" ||
  fail "tracks with a byte-order mark exited $?: $(cat "$work/bom.err")"
[ -s "$work/plain.jsonl" ] || fail "no events from the overtake fixture"
cmp -s "$work/plain.jsonl" "$work/bom.jsonl" || fail "a byte-order mark changed the events"

# --- a failed run leaves no events file; a good one leaves the complete file and no .partial --------
echo '{"type":"old"}' > "$work/events.jsonl"
"$kestrel" traffic --roads "$roads" --tracks "$work/nan.csv" --events "$work/events.jsonl" 2> /dev/null
[ $? = 2 ] || fail "bad tracks with --events did not exit 2"
[ ! -e "$work/events.jsonl" ] || fail "a failed run left an events file: $(head -c 200 "$work/events.jsonl")"
[ ! -e "$work/events.jsonl.partial" ] || fail "a run failed on its input left a .partial file"
"$kestrel" traffic --roads "$roads" --tracks "$data/overtake_tracks.csv" --events "$work/events.jsonl" 2> /dev/null ||
  fail "good run with --events exited $?"
cmp -s "$work/events.jsonl" "$work/plain.jsonl" || fail "--events differs from stdout"
[ ! -e "$work/events.jsonl.partial" ] || fail "a finished run left its .partial file"

# --- killed mid-run: no OUT, and OUT.partial holds whole lines ---------------------------------------
# 60 cars driving the fixture's road for 10 minutes at 10 Hz (360k rows, several seconds of work).
awk 'BEGIN { print "t,track_id,lat,lon";
             for (c = 0; c < 60; ++c) for (k = 0; k < 6000; ++k) {
               x = (c * 37 + k * 0.1 * (14 + (c % 9) * 2)) % 1000;
               printf "%.2f,%d,%.8f,%.8f\n", k * 0.1, c, 58.41078 - (c % 2) * 0.00003, 15.6214 + x * 0.0000171 }
           }' > "$work/long.csv"
"$kestrel" traffic --roads "$roads" --tracks "$work/long.csv" --events "$work/killed.jsonl" 2> /dev/null &
pid=$!
for _ in $(seq 1 200); do
  [ -s "$work/killed.jsonl.partial" ] && break
  sleep 0.05
done
sleep 0.3
kill -9 "$pid" 2> /dev/null || fail "the run finished before it could be killed (make long.csv longer)"
wait "$pid" 2> /dev/null
[ ! -e "$work/killed.jsonl" ] || fail "a killed run left a file that looks complete"
[ -s "$work/killed.jsonl.partial" ] || fail "a killed run left no partial events (nothing reported as it happened)"
/usr/bin/python3 -c "
import json, sys
lines = open(sys.argv[1]).read().split('\n')
assert lines[-1] == '', 'the last line is cut'
for l in lines[:-1]: json.loads(l)
print(len(lines) - 1, 'whole events before the kill')" "$work/killed.jsonl.partial" || fail "partial events are not whole JSON lines"
echo "tracks CSV CLI checks passed"
