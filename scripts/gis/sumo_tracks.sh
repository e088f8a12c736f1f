#!/usr/bin/env bash
# Generates map-matching ground truth with SUMO on an OSM extract:
#   netconvert (OSM -> SUMO net), randomTrips.py (random passenger trips), sumo (FCD output in
#   WGS84), then scripts/gis/fcd_to_tracks.py adds geolocation noise (per-track bias + per-sample
#   Gaussian spread) and writes tracks.csv (t,track_id,lat,lon) and truth.csv (true way id and
#   direction per row).
# usage: scripts/gis/sumo_tracks.sh OUTDIR [OSM_FILE] [END_S] [PERIOD_S] [BIAS_M] [SIGMA_M] [SEED] [STEP_S]
#   PERIOD_S: one new trip every PERIOD_S seconds; STEP_S: simulation step = fix interval (1 s; 0.1 = 10 Hz)
set -euo pipefail
out=${1:?usage: sumo_tracks.sh OUTDIR [OSM_FILE] [END_S] [PERIOD_S] [BIAS_M] [SIGMA_M] [SEED] [STEP_S]}
here=$(cd "$(dirname "$0")" && pwd)
osm=${2:-$here/../../../shared/data/osm/monaco-condamine-roads.osm}
end=${3:-900}
period=${4:-3}
bias=${5:-3}
sigma=${6:-5}
seed=${7:-42}
step=${8:-1}
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}
mkdir -p "$out"
netconvert --osm-files "$osm" -o "$out/net.net.xml" --geometry.remove false --ramps.guess false \
  --junctions.join false --no-turnarounds false --offset.disable-normalization false \
  --osm.elevation false --tls.guess false --output.original-names true \
  --keep-edges.by-vclass passenger --no-warnings > "$out/netconvert.log" 2>&1
python3 "$SUMO_HOME/tools/randomTrips.py" -n "$out/net.net.xml" -o "$out/trips.trips.xml" \
  -r "$out/routes.rou.xml" -e "$end" -p "$period" --seed "$seed" --validate --fringe-factor 5 \
  --min-distance 300 > "$out/randomtrips.log" 2>&1
sumo -n "$out/net.net.xml" -r "$out/routes.rou.xml" --step-length "$step" --fcd-output "$out/fcd.xml" \
  --fcd-output.geo true --seed "$seed" --no-step-log true --no-warnings true --end $((end + 1200)) \
  > "$out/sumo.log" 2>&1
python3 "$here/fcd_to_tracks.py" "$out/fcd.xml" "$out/tracks.csv" "$out/truth.csv" --bias-m "$bias" \
  --sigma-m "$sigma" --seed "$seed"
echo "wrote $out/tracks.csv and $out/truth.csv"
