# station fuzz target: the run folder's telemetry CSV reader of the replay (apps/kestrel/station/replay.cpp).
# The HTTP requests are parsed by Beast and their bodies by nlohmann, not by the station's own code.
target_compile_options(kestrel_station PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
kestrel_fuzzer(NAME station_telemetry_csv_fuzzer SRCS telemetry_csv_fuzzer.cpp DEPS kestrel_station)
# ... and what the station makes of fleet-bus messages (bus.cpp's BusPicture, behind fleet::decode).
kestrel_fuzzer(NAME station_bus_fuzzer SRCS bus_fuzzer.cpp DEPS kestrel_station kestrel::fleet)
