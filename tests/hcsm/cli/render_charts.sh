#!/usr/bin/env bash
# hcsm_cli_dot_renders: Graphviz's `dot` accepts what `kestrel hcsm dot` writes for every shipped
# chart (kernel/charts, tasks/charts) and every golden chart, and for the mission chart with a run
# drawn on it (--trace). Any Graphviz error, or a non-zero exit, fails.
#   render_charts.sh KESTREL DOT SOURCE_DIR
set -uo pipefail
kestrel="$1"
dot="$2"
src="$3"
failed=0
render() {  # label, kestrel hcsm dot arguments...
  local label="$1"; shift
  local err
  if ! "$kestrel" hcsm dot "$@" > "$tmp/chart.dot"; then
    echo "FAILED $label: kestrel hcsm dot $*"; failed=$((failed + 1)); return
  fi
  if ! err="$("$dot" -Tsvg "$tmp/chart.dot" -o "$tmp/chart.svg" 2>&1)" || grep -qi "error" <<< "$err"; then
    echo "FAILED $label: Graphviz rejected it:"; echo "$err"; failed=$((failed + 1)); return
  fi
  [ -s "$tmp/chart.svg" ] || { echo "FAILED $label: empty SVG"; failed=$((failed + 1)); return; }
  echo "ok $label"
}
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for chart in "$src"/kernel/charts/*.scxml "$src"/tasks/charts/*.scxml "$src"/tests/hcsm/golden/*.scxml; do
  render "$(basename "$chart")" "$chart"
done
render "push_button_mission with its golden run" "$src/tasks/charts/push_button_mission.scxml" \
  --trace "$src/tests/hcsm/shipped/push_button_mission.trace.jsonl"
[ "$failed" -eq 0 ]
