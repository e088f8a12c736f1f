# gis: geodesy (GeographicLib), road network model and builder, OSM (libosmium) and GeoJSON import,
# SQLite store (WAL, R*Tree), in-memory spatial index and queries, HMM map matching, elevation
# (flat / ESRI ASCII grid / GeoTIFF) with ray-terrain intersection, PNG rendering (OpenCV).
# Depends on core only. libosmium is header-only and ships no CMake config in Debian:
# found here with find_path, with its codecs (zlib, bzip2, expat) and protozero.
find_path(OSMIUM_INCLUDE_DIR osmium/version.hpp)
find_path(PROTOZERO_INCLUDE_DIR protozero/version.hpp)
if(OSMIUM_INCLUDE_DIR AND PROTOZERO_INCLUDE_DIR)
  set(KESTREL_OSMIUM_FOUND TRUE)
endif()
kestrel_require(KESTREL_OSMIUM_FOUND "libosmium and protozero" "libosmium2-dev")
find_package(TIFF QUIET)
kestrel_require(TIFF_FOUND "libtiff" "libtiff-dev")
find_path(GEOTIFF_INCLUDE_DIR geotiff/geotiffio.h)
find_library(GEOTIFF_LIBRARY geotiff)
if(GEOTIFF_INCLUDE_DIR AND GEOTIFF_LIBRARY)
  set(KESTREL_GEOTIFF_FOUND TRUE)
endif()
kestrel_require(KESTREL_GEOTIFF_FOUND "libgeotiff" "libgeotiff-dev")
find_package(ZLIB QUIET)
kestrel_require(ZLIB_FOUND "zlib" "zlib1g-dev")
find_package(BZip2 QUIET)
kestrel_require(BZIP2_FOUND "bzip2" "libbz2-dev")
find_package(EXPAT QUIET)
kestrel_require(EXPAT_FOUND "expat" "libexpat1-dev")

kestrel_module(NAME gis
  SRCS src/geodesy.cpp
       src/road_network.cpp
       src/road_network_builder.cpp
       src/road_defaults.cpp
       src/osm_import.cpp
       src/geojson_import.cpp
       src/sqlite_store.cpp
       src/load.cpp
       src/map_matching.cpp
       src/route_cache.cpp
       src/tracks_csv.cpp
       src/elevation.cpp
       src/elevation_geotiff.cpp
       src/render.cpp
  DEPS kestrel::core
  PRIVATE_DEPS ${GeographicLib_LIBRARIES} SQLite::SQLite3 nlohmann_json::nlohmann_json
               ZLIB::ZLIB BZip2::BZip2 EXPAT::EXPAT Threads::Threads
               ${GEOTIFF_LIBRARY} TIFF::TIFF
               opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(kestrel_gis SYSTEM PRIVATE ${OSMIUM_INCLUDE_DIR} ${PROTOZERO_INCLUDE_DIR}
  ${OpenCV_INCLUDE_DIRS})

# GeoPackage / Shapefile import and export (GDAL/OGR): a library of its own, so that only its users (the
# CLI's gis import/export, tests/gis) link GDAL; its header (ogr_io.hpp) has no GDAL types.
find_package(GDAL QUIET)
kestrel_require(GDAL_FOUND "GDAL/OGR" "libgdal-dev")
add_library(kestrel_gis_ogr src/ogr_io.cpp)
add_library(kestrel::gis_ogr ALIAS kestrel_gis_ogr)
target_link_libraries(kestrel_gis_ogr PUBLIC kestrel::gis
  PRIVATE $<BUILD_INTERFACE:kestrel_warnings> GDAL::GDAL nlohmann_json::nlohmann_json)
