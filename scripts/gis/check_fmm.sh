#!/usr/bin/env bash
# Map matching on FMM's Stockholm example vs FMM's published result (mr.txt).
# usage: check_fmm.sh KESTREL OUTDIR [MIN_PERCENT]
set -euo pipefail
kestrel=$1 out=$2 min=${3:-0}
here=$(cd "$(dirname "$0")" && pwd)
S=$here/../../../shared/data/mapmatch/fmm-example/stockholm
mkdir -p "$out"
python3 "$here/fmm_to_geojson.py" network "$S/edges.shp" "$out/stockholm.geojson" > /dev/null
python3 "$here/fmm_to_geojson.py" trips "$S/trips.csv" "$out/trips.csv"
"$kestrel" gis import "$out/stockholm.geojson" --db "$out/stockholm.sqlite" > /dev/null
# FMM ran with -k 8 -r 0.003 -e 0.0005 (degrees): ~300 m radius, ~50 m GPS error
"$kestrel" gis match --roads "$out/stockholm.sqlite" --tracks "$out/trips.csv" --out "$out/matched.csv" \
  --radius-m 300 --sigma-m 50 --beta-m 100 --max-candidates 8 --max-gap-s 1000 > /dev/null
python3 "$here/eval_fmm.py" "$out/matched.csv" "$S/mr.txt" "$min"
