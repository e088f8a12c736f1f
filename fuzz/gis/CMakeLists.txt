# gis fuzz targets: the GeoJSON and OSM XML readers (through the network builder), the tracks CSV
# reader and the ESRI ASCII elevation grid.
# The library is instrumented too, so coverage guides the fuzzer into the readers' internals.
target_compile_options(kestrel_gis PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
kestrel_fuzzer(NAME gis_geojson_fuzzer SRCS geojson_fuzzer.cpp DEPS kestrel::gis)
kestrel_fuzzer(NAME gis_tracks_csv_fuzzer SRCS tracks_csv_fuzzer.cpp DEPS kestrel::gis)
kestrel_fuzzer(NAME gis_osm_fuzzer SRCS osm_fuzzer.cpp DEPS kestrel::gis)
kestrel_fuzzer(NAME gis_grid_fuzzer SRCS grid_fuzzer.cpp DEPS kestrel::gis)
