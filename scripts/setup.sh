#!/usr/bin/env bash
# Installs, from Debian 12's packages, whatever Kestrel needs and is missing. Idempotent, and fast
# when everything is present: it asks dpkg first and calls apt-get only for what is missing.
# Run as root (or with sudo available). `--train` also installs the detector's training tools.
set -euo pipefail

# Only what the build and the tests use; each line says who. (Not here, because nothing in the build
# or the tests runs them: osmium-tool, for the manual osmium count in docs/GIS.md.)
PACKAGES=(
  # toolchain: compiler, CMake + Ninja, ccache (cmake/KestrelOptions.cmake), pkg-config
  # (cmake/KestrelDeps.cmake, tests/install), git, python3 (tests/kernel, tests/reasoning, scripts/)
  g++ cmake ninja-build ccache pkg-config git python3
  # clang + its sanitizer/libFuzzer runtime: the fuzz build (fuzz/, scripts/quickstart test)
  clang libclang-rt-14-dev
  # libraries (cmake/KestrelDeps.cmake, gis/CMakeLists.txt)
  libeigen3-dev libopencv-dev libgeographiclib-dev libboost-dev libsqlite3-dev libpugixml-dev
  libopencv-contrib-dev opencv-data  # vision/: ArUco (opencv_aruco), Haar cascades (detect_thesis.cpp)
  opencv-doc  # tests/vision: vtest.avi, OpenCV's pedestrian video, for the Haar confirmation test (detect_test.cpp)
  libapriltag-dev  # vision/src/markers*.cpp: the AprilTag families of the marker detector
  nlohmann-json3-dev duktape-dev libosmium2-dev libprotozero-dev libbz2-dev zlib1g-dev libexpat1-dev
  libtiff-dev libgeotiff-dev
  libssl-dev  # mavlink/: SHA-256 of MAVLink v2 signing (libcrypto)
  nodejs  # tests/mavlink/js, tests/station/browser: node-mavlink and puppeteer-core (npm ci below)
  libgdal-dev gdal-bin  # gis/src/ogr_io.cpp: GeoPackage/Shapefile import+export; tests/gis: ogr2ogr writes a GeoPackage
  # tests and benchmarks (tests/, bench/)
  libgtest-dev libbenchmark-dev
  # Graphviz: tests/hcsm renders every shipped chart's DOT with `dot`
  graphviz
  # the peer engine of bench/hcsm (optional: hcsm_bench builds without it)
  qt6-scxml-dev
  # traffic simulator for the reasoning and map-matching scenarios (tests/gis, tests/reasoning)
  sumo sumo-tools
  libjs-leaflet  # kestrel station: Leaflet served locally to its page (apps/kestrel/station)
  chromium  # tests/station/browser: the page in headless Chromium, driven by puppeteer-core (npm)
  libmosquitto-dev  # fleet/: the MQTT client of the fleet bus (docs/FLEET.md)
  mosquitto  # tests/fleet: the MQTT broker the fleet-bus tests start on loopback
)
# `scripts/setup.sh --train` adds what retraining the thermal detector needs
# (scripts/vision/train_detector.py); neither the build nor the tests use these.
if [ "${1:-}" = "--train" ]; then
  PACKAGES+=(python3-torch python3-opencv python3-numpy)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# npm ships with some nodejs builds and separately in Debian's: add Debian's only when it is absent.
if ! command -v npm >/dev/null 2>&1; then missing+=(npm); fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
else
  echo "setup: installing ${#missing[@]} missing packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# npm packages of the tests, from their committed package-lock.json (node_modules is git-ignored):
# puppeteer-core (tests/station/browser); node-mavlink, the independent MAVLink implementation, and
# mavlink-mappings (mavlink/tools/gen_messages.js) in tests/mavlink/js.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
for dir in tests/station/browser tests/mavlink/js; do
  lock="$root/$dir/package-lock.json"
  stamp="$root/$dir/node_modules/.package-lock.json"
  if [ ! -f "$stamp" ] || [ "$lock" -nt "$stamp" ]; then
    echo "setup: npm ci in $dir"
    npm ci --prefix "$root/$dir" --no-audit --no-fund --loglevel=error >/dev/null
  fi
done
echo "setup: done"
