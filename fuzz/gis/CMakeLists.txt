# gis fuzz targets: the GeoJSON reader (through the network builder) and the tracks CSV reader.
# The library is instrumented too, so coverage guides the fuzzer into the readers' internals.
target_compile_options(kestrel_gis PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
kestrel_fuzzer(NAME gis_geojson_fuzzer SRCS geojson_fuzzer.cpp DEPS kestrel::gis)
kestrel_fuzzer(NAME gis_tracks_csv_fuzzer SRCS tracks_csv_fuzzer.cpp DEPS kestrel::gis)
