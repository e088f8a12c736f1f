#!/usr/bin/env bash
# Exit statuses and messages of the CLI on bad usage and bad input.
set -uo pipefail
kestrel="$1"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fails=0
expect() {  # expected-status pattern -- command...
  local want="$1" pattern="$2"; shift 2
  "$@" > "$tmp/out" 2> "$tmp/err"; local got=$?
  if [ "$got" != "$want" ] || ! grep -qE -- "$pattern" "$tmp/out" "$tmp/err"; then
    echo "FAIL: '$*' exited $got (want $want), output: $(cat "$tmp/out" "$tmp/err")" >&2
    fails=$((fails + 1))
  fi
}
expect 0 "usage: kestrel"         "$kestrel" --help
expect 2 "usage: kestrel"         "$kestrel"
expect 2 "unknown area"           "$kestrel" nosuch
expect 0 "kestrel mission run"    "$kestrel" mission --help
expect 0 "--area"                 "$kestrel" mission run --help
expect 2 "unknown verb"           "$kestrel" mission fly
expect 2 "unknown option --bogus" "$kestrel" mission run --bogus
expect 2 "needs a value"          "$kestrel" mission run --alt
expect 2 "expects a number"       "$kestrel" mission run --alt high
expect 2 "between 2 and 500"      "$kestrel" mission run --alt 1000
expect 2 "lat1,lon1,lat2,lon2"    "$kestrel" mission run --area 1,2,3 --out "$tmp/o"
printf '{"type": "Polygon",\n "coordinates": [[[1,2],]]}\n' > "$tmp/bad.geojson"
expect 2 "bad.geojson:2:"         "$kestrel" mission run --area "$tmp/bad.geojson" --out "$tmp/o"
printf '<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">\n<state id="a">\n<transition target="nope"/></state></scxml>\n' > "$tmp/bad.scxml"
expect 2 "bad.scxml:3:"           "$kestrel" mission run --chart "$tmp/bad.scxml" --out "$tmp/o"
if [ "$fails" -eq 0 ]; then echo "13 passed, 0 failed"; else echo "$((13 - fails)) passed, $fails failed"; exit 1; fi
