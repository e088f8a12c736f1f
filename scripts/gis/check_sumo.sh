#!/usr/bin/env bash
# Map-matching check on SUMO traffic: simulate (sumo_tracks.sh), match with `kestrel gis match`,
# score (eval_match.py). Used by the gis_sumo_scenario test with a short scenario; the figures in
# docs/GIS.md come from the 900 s scenario (END_S=900).
# usage: check_sumo.sh KESTREL OUTDIR END_S SIGMA_M MIN_PERCENT MIN_ROAD_PERCENT [SEED] [BIAS_M] [STEP_S]
#   MIN_PERCENT: floor on right road+direction over all positions; MIN_ROAD_PERCENT: floor on
#   right road+direction on road stretches (outside crossings); bias per track up to BIAS_M (3 m);
#   STEP_S: fix interval (1 s; 0.1 = a tracker's 10 Hz).
set -euo pipefail
kestrel=$1 out=$2 end=$3 sigma=$4 min=$5 minroad=$6 seed=${7:-42} bias=${8:-3} step=${9:-1}
here=$(cd "$(dirname "$0")" && pwd)
osm=$here/../../../shared/data/osm/monaco-condamine-roads.osm
"$here/sumo_tracks.sh" "$out" "$osm" "$end" 3 "$bias" "$sigma" "$seed" "$step" > /dev/null
"$kestrel" gis import "$osm" --db "$out/roads.sqlite" > /dev/null
"$kestrel" gis export --db "$out/roads.sqlite" --geojson "$out/roads.geojson"
"$kestrel" gis match --roads "$out/roads.sqlite" --tracks "$out/tracks.csv" --out "$out/matched.csv"
python3 "$here/eval_match.py" "$out/matched.csv" "$out/truth.csv" --network "$out/roads.geojson" \
  --min-percent "$min" --min-road-percent "$minroad"
