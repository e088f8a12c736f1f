#!/usr/bin/env bash
# cli.install: installs the build tree into a prefix inside it, builds the consumer project of
# tests/install against that prefix twice — with find_package(Kestrel) and with pkg-config — runs
# both, then moves the prefix and checks that the installed CLI finds its charts and the learned
# detector's model (share/kestrel/models) beside itself.
#   run_install_test.sh BUILD_DIR SOURCE_DIR [SHARED_DATA]   (SHARED_DATA: default SOURCE_DIR/../shared/data)
set -euo pipefail
build="$(cd "$1" && pwd)"
src="$(cd "$2" && pwd)"
data="$(cd "${3:-$src/../shared/data}" && pwd)"
work="$build/install-test"
rm -rf "$work"
mkdir -p "$work"
prefix="$work/prefix"

cmake --install "$build" --prefix "$prefix" > "$work/install.log" 2>&1 || { cat "$work/install.log"; exit 1; }
for f in bin/kestrel include/kestrel/hcsm/chart.hpp include/kestrel/core/input_error.hpp \
         lib/libkestrel_hcsm.a lib/cmake/Kestrel/KestrelConfig.cmake lib/pkgconfig/kestrel.pc \
         share/kestrel/charts/flight_modes.scxml share/kestrel/charts/flight_modes.bindings.json \
         share/kestrel/charts/push_button_mission.scxml share/kestrel/examples/vehicles/rmax.json \
         share/kestrel/models/hituav_centernet.onnx share/kestrel/models/hituav_centernet.json; do
  [ -e "$prefix/$f" ] || { echo "install: $f missing under $prefix"; exit 1; }
done

# find_package(Kestrel)
cmake -S "$src/tests/install" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" > "$work/configure.log" 2>&1 \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
"$work/consumer/kestrel_consumer" "$prefix/share/kestrel/charts"

# pkg-config (static libraries: --static brings their dependencies)
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
[ "$(realpath "$(pkg-config --variable=chartdir kestrel)")" = "$prefix/share/kestrel/charts" ] \
  || { echo "pkg-config chartdir: $(pkg-config --variable=chartdir kestrel)"; exit 1; }
# shellcheck disable=SC2046
c++ -std=c++20 "$src/tests/install/consumer.cpp" -o "$work/pc_consumer" $(pkg-config --cflags --static --libs kestrel)
"$work/pc_consumer" "$prefix/share/kestrel/charts"

# The installed CLI: its version, and charts found from its own folder (also after a move).
"$prefix/bin/kestrel" hcsm check "$prefix/share/kestrel/charts/flight_modes.scxml"
mv "$prefix" "$work/moved"
out="$("$work/moved/bin/kestrel" --version)"
echo "$out"
case "$out" in
  "kestrel "*"(shared files: $work/moved/share/kestrel)") ;;
  *) echo "the moved CLI does not find share/kestrel beside itself"; exit 1 ;;
esac

# The moved CLI's learned detector finds its model in share/kestrel/models (run from another folder,
# so nothing relative to the working directory can stand in): one held-out HIT-UAV frame with people.
frame="$data/thermal/hit-uav/JPEGImages/1_100_60_0_06307.jpg"
(cd / && "$work/moved/bin/kestrel" vision detect --thermal "$frame" --out "$work/detect.jsonl")
grep -q '"person"' "$work/detect.jsonl" || { echo "vision detect: no person in $work/detect.jsonl"; exit 1; }
# ... and it is that folder it reads: without it, exit 2 naming the missing file there.
mv "$work/moved/share/kestrel/models" "$work/models.away"
set +e
err="$(cd / && "$work/moved/bin/kestrel" vision detect --thermal "$frame" --out "$work/detect2.jsonl" 2>&1)"
rc=$?
set -e
mv "$work/models.away" "$work/moved/share/kestrel/models"
case "$rc:$err" in
  "2:"*"$work/moved/share/kestrel/models/hituav_centernet"*) ;;
  *) echo "vision detect without share/kestrel/models: rc=$rc: $err"; exit 1 ;;
esac
echo "install test: ok"
