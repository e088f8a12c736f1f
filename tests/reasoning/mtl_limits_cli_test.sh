#!/usr/bin/env bash
# A monitoring rule nested 50,000 deep (`!` or `(`) crashed `kestrel mission run` with a segfault (the MTL
# parser recursed without a limit): now it is refused with its file, line and column and exit 2, before
# anything flies. A rule with `always` nested 60 deep is one window (always always X is always X) and the
# mission runs with it.
# usage: mtl_limits_cli_test.sh KESTREL WORK_DIR
set -u
kestrel=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
for op in '!' '('; do
  name=$([ "$op" = '!' ] && echo not || echo paren)
  { printf 'deep: '; head -c 50000 /dev/zero | tr '\0' "$op"; printf 'true\n'; } > "$work/$name.rules"
  "$kestrel" mission run --no-default-monitors --monitors "$work/$name.rules" --out "$work/$name" \
    > /dev/null 2> "$work/$name.err"
  rc=$?
  [ "$rc" = 2 ] || fail "$name: exit $rc (139 is the old segfault): $(head -c 300 "$work/$name.err")"
  grep -q "$name.rules:1:135: monitor rule 'deep': a formula nested at most 128 levels deep" "$work/$name.err" ||
    fail "$name: message $(head -c 300 "$work/$name.err")"
done
rule="always60: $(for i in $(seq 60); do printf 'always '; done)state.alt_m > -1000"
"$kestrel" mission run --no-default-monitors --monitor "$rule" --out "$work/always60" > "$work/always60.txt" 2>&1 ||
  fail "mission with a 60-deep always rule exited $?: $(tail -3 "$work/always60.txt")"
grep -q "monitor    1 rules, no violation" "$work/always60.txt" || fail "always60: $(grep monitor "$work/always60.txt")"
echo "MTL limit checks passed"
