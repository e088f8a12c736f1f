# traffic: traffic monitoring over the reasoning core (docs/TRAFFIC.md) — the pipeline from matched road
# positions to recognised chronicles (anchoring, along-road filters, crossings and turns, stop and speed
# fits, pairwise relations), its GIS glue (network facts, online map matching of raw tracks), the event
# JSON, the standard traffic chronicles and `traffic::run`, the one call from files to events.
# Depends on kestrel::reasoning (streams, MTL, chronicles) and kestrel::gis (map matching, the CSV readers).
kestrel_module(NAME traffic
  SRCS
    src/primitives.cpp
    src/geometry.cpp
    src/pipeline.cpp
    src/anchoring.cpp
    src/car.cpp
    src/crossings.cpp
    src/turns.cpp
    src/speeds.cpp
    src/relations.cpp
    src/gis_feed.cpp
    src/event_json.cpp
    src/event_place.cpp
    src/run.cpp
  DEPS kestrel::reasoning kestrel::gis kestrel::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

# The standard chronicles are compiled in from examples/chronicles/traffic.chron (one source of truth).
set(KESTREL_STD_CHRONICLES ${CMAKE_SOURCE_DIR}/examples/chronicles/traffic.chron)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${KESTREL_STD_CHRONICLES})
file(READ ${KESTREL_STD_CHRONICLES} KESTREL_STD_CHRONICLES_TEXT)
configure_file(src/standard_chronicles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/standard_chronicles.cpp @ONLY)
target_sources(kestrel_traffic PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/standard_chronicles.cpp)
