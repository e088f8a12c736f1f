# gis tests: unit tests (GoogleTest, label unit) and CLI golden tests on fixtures and shared data.
kestrel_test(NAME gis_geodesy_test SRCS geodesy_test.cpp DEPS kestrel::gis)
kestrel_test(NAME gis_road_network_test SRCS road_network_test.cpp DEPS kestrel::gis)
kestrel_test(NAME gis_import_test SRCS import_test.cpp DEPS kestrel::gis)
kestrel_test(NAME gis_store_test SRCS store_test.cpp DEPS kestrel::gis SQLite::SQLite3)
kestrel_test(NAME gis_map_matching_test SRCS map_matching_test.cpp DEPS kestrel::gis)
kestrel_test(NAME gis_tracks_csv_test SRCS tracks_csv_test.cpp DEPS kestrel::gis)
kestrel_test(NAME gis_elevation_test SRCS elevation_test.cpp DEPS kestrel::gis)
# GeoPackage / Shapefile through GDAL/OGR (round trips, a GeoPackage by ogr2ogr, bad files)
kestrel_test(NAME gis_ogr_io_test SRCS ogr_io_test.cpp DEPS kestrel::gis_ogr)
# the import test reads OSM with libosmium itself (an independent count)
find_package(ZLIB REQUIRED)
find_package(BZip2 REQUIRED)
find_package(EXPAT REQUIRED)
target_include_directories(gis_import_test SYSTEM PRIVATE ${OSMIUM_INCLUDE_DIR} ${PROTOZERO_INCLUDE_DIR})
target_link_libraries(gis_import_test PRIVATE ZLIB::ZLIB BZip2::BZip2 EXPAT::EXPAT Threads::Threads)
# the elevation test writes its GeoTIFF fixtures with libtiff + libgeotiff
find_package(TIFF REQUIRED)
target_link_libraries(gis_elevation_test PRIVATE ${GEOTIFF_LIBRARY} TIFF::TIFF)

if(TARGET kestrel)
  set(G ${CMAKE_CURRENT_BINARY_DIR}/cli)
  file(MAKE_DIRECTORY ${G})
  set(OSM ${KESTREL_SHARED_DATA}/osm)
  add_test(NAME gis_cli_import_pbf
    COMMAND kestrel gis import ${OSM}/monaco.osm.pbf --db ${G}/monaco.sqlite)
  set_tests_properties(gis_cli_import_pbf PROPERTIES LABELS cli FIXTURES_SETUP gis_monaco_db
    PASS_REGULAR_EXPRESSION "\"crossings\":1242,.*\"lanes\":3214,.*\"roads\":1823")
  add_test(NAME gis_cli_info COMMAND kestrel gis info --db ${G}/monaco.sqlite)
  set_tests_properties(gis_cli_info PROPERTIES LABELS cli FIXTURES_REQUIRED gis_monaco_db
    PASS_REGULAR_EXPRESSION "^\\{\"connections\":[0-9]+,\"crossings\":1242,\"edges\":[0-9]+,\"lanes\":3214,\"length_km\":[0-9.]+,\"nodes\":[0-9]+,\"roads\":1823\\}")
  add_test(NAME gis_cli_export COMMAND kestrel gis export --db ${G}/monaco.sqlite --geojson ${G}/monaco.geojson)
  set_tests_properties(gis_cli_export PROPERTIES LABELS cli FIXTURES_REQUIRED gis_monaco_db FIXTURES_SETUP gis_monaco_geojson)
  add_test(NAME gis_cli_reimport_export COMMAND kestrel gis import ${G}/monaco.geojson --db ${G}/monaco2.sqlite)
  set_tests_properties(gis_cli_reimport_export PROPERTIES LABELS cli FIXTURES_REQUIRED gis_monaco_geojson
    PASS_REGULAR_EXPRESSION "\"roads\":1823")
  add_test(NAME gis_cli_render COMMAND kestrel gis render --roads ${OSM}/monaco-condamine-roads.osm --png ${G}/condamine.png --size 800)
  set_tests_properties(gis_cli_render PROPERTIES LABELS cli)
  add_test(NAME gis_cli_match
    COMMAND kestrel gis match --roads ${CMAKE_CURRENT_SOURCE_DIR}/data/tjunction.geojson
            --tracks ${CMAKE_CURRENT_SOURCE_DIR}/data/tracks_tjunction.csv --out ${G}/matched.csv)
  set_tests_properties(gis_cli_match PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "\\{\"on_road\":5,\"positions\":6,\"tracks\":2\\}")
  add_test(NAME gis_cli_match_golden
    COMMAND ${CMAKE_COMMAND} -E compare_files ${G}/matched.csv ${CMAKE_CURRENT_SOURCE_DIR}/data/matched_tjunction.csv)
  set_tests_properties(gis_cli_match_golden PROPERTIES LABELS cli DEPENDS gis_cli_match)
  # bad input exits 2 with file:line; bad usage exits 2
  add_test(NAME gis_cli_bad_tracks
    COMMAND sh -c "$<TARGET_FILE:kestrel> gis match --roads ${CMAKE_CURRENT_SOURCE_DIR}/data/tjunction.geojson --tracks ${CMAKE_CURRENT_SOURCE_DIR}/data/tracks_bad.csv --out ${G}/bad.csv 2>&1; echo rc=$?")
  set_tests_properties(gis_cli_bad_tracks PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "tracks_bad.csv:3:10: lon: expected a finite number, found 'east'.*rc=2")
  add_test(NAME gis_cli_bad_geojson
    COMMAND sh -c "$<TARGET_FILE:kestrel> gis import ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_coordinate.geojson --db ${G}/bad.sqlite 2>&1; echo rc=$?")
  set_tests_properties(gis_cli_bad_geojson PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "feature #1 \\(id r7\\): coordinate 1: coordinate out of range.*rc=2")
  # GeoPackage / Shapefile (GDAL/OGR): export and import give the network back; a file GDAL cannot
  # open is bad input naming the file (exit 2)
  add_test(NAME gis_cli_ogr_round_trip
    COMMAND sh -c "k=$<TARGET_FILE:kestrel>; d=${G}/ogr; rm -rf $d; mkdir -p $d && $k gis import ${CMAKE_CURRENT_SOURCE_DIR}/data/tjunction.geojson --db $d/a.sqlite > /dev/null && $k gis export --db $d/a.sqlite --geojson $d/a.geojson --gpkg $d/a.gpkg --shp $d/a_shp && $k gis import $d/a.gpkg --db $d/b.sqlite > /dev/null && $k gis import $d/a_shp --db $d/c.sqlite > /dev/null && $k gis export --db $d/b.sqlite --geojson $d/b.geojson && $k gis export --db $d/c.sqlite --geojson $d/c.geojson && cmp $d/a.geojson $d/b.geojson && cmp $d/a.geojson $d/c.geojson && echo round-trip-ok")
  set_tests_properties(gis_cli_ogr_round_trip PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "round-trip-ok")
  add_test(NAME gis_cli_bad_gpkg
    COMMAND sh -c "$<TARGET_FILE:kestrel> gis import ${CMAKE_CURRENT_SOURCE_DIR}/data/not_a_geopackage.gpkg --db ${G}/bad.sqlite 2>&1; echo rc=$?")
  set_tests_properties(gis_cli_bad_gpkg PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "not_a_geopackage.gpkg: not a vector dataset GDAL/OGR can open.*rc=2")
  add_test(NAME gis_cli_usage COMMAND sh -c "$<TARGET_FILE:kestrel> gis info 2>&1; echo rc=$?")
  set_tests_properties(gis_cli_usage PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "needs --db.*rc=2")
  add_test(NAME gis_cli_missing_db COMMAND sh -c "$<TARGET_FILE:kestrel> gis info --db ${G}/nope.sqlite 2>&1; echo rc=$?")
  set_tests_properties(gis_cli_missing_db PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "nope.sqlite: no such file.*rc=2")
endif()

# Scenario checks on real data (label scenario): FMM's Stockholm example against FMM's published
# match, and a short SUMO simulation of La Condamine traffic (seed 42, 150 s of departures) with the
# issue's worst-case noise: bias up to 3 m per track, sigma 5 m per axis per fix. Floors just below
# the measured 98.05 % (all positions) and 98.25 % (road stretches).
find_program(KESTREL_SUMO sumo)
find_package(Python3 COMPONENTS Interpreter QUIET)
if(TARGET kestrel AND Python3_FOUND)
  add_test(NAME gis_fmm_stockholm
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/../../scripts/gis/check_fmm.sh $<TARGET_FILE:kestrel> ${G}/fmm 92)
  set_tests_properties(gis_fmm_stockholm PROPERTIES LABELS scenario PASS_REGULAR_EXPRESSION "agreement: 1[34]/14")
  if(KESTREL_SUMO)
    add_test(NAME gis_sumo_scenario
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/../../scripts/gis/check_sumo.sh $<TARGET_FILE:kestrel> ${G}/sumo 150 5 97.5 97.8 42 3)
    set_tests_properties(gis_sumo_scenario PROPERTIES LABELS scenario TIMEOUT 300)
  endif()
endif()

# issue 19: import and export killed with SIGKILL, a non-store --db, no road, a 12,525 km road
if(TARGET kestrel)
  add_test(NAME cli.gis_import_hardening
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/import_hardening_test.py $<TARGET_FILE:kestrel>)
  set_tests_properties(cli.gis_import_hardening PROPERTIES LABELS cli TIMEOUT 300)
endif()
