#!/usr/bin/env bash
# hcsm_cli_check_all_charts: every *.scxml under the source tree passes `kestrel hcsm check` (each
# with its declared bindings, X.bindings.json beside it, when it has host calls). Charts named
# bad_*.scxml are the attack and error fixtures: they must be refused (exit 1 or 2) with a
# file:line:col diagnostic. Build folders and .git are skipped.
#   check_all_charts.sh KESTREL SOURCE_DIR
set -uo pipefail
kestrel="$1"
src="$2"
n=0
failed=0
while IFS= read -r -d '' chart; do
  n=$((n + 1))
  out="$("$kestrel" hcsm check "$chart" 2>&1)"
  rc=$?
  case "$(basename "$chart")" in
    bad_*)
      if [ "$rc" -eq 0 ] || ! grep -q "$(basename "$chart"):[0-9]*:[0-9]*: " <<< "$out"; then
        echo "FAILED (should be refused with file:line:col) $chart (exit $rc)"; echo "$out"; failed=$((failed + 1))
      fi ;;
    *)
      if [ "$rc" -ne 0 ]; then
        echo "FAILED $chart (exit $rc)"; echo "$out"; failed=$((failed + 1))
      fi ;;
  esac
done < <(find "$src" \( -name 'build*' -o -name '.git' \) -prune -o -name '*.scxml' -print0 | sort -z)
echo "$n charts checked, $failed failed"
[ "$n" -gt 0 ] && [ "$failed" -eq 0 ]
