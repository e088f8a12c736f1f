# reasoning: stream reasoning — streams, metric temporal logic (execution monitoring), chronicle
# language and recognition, anchoring, qualitative relations, the traffic pipeline.
# Depends on kestrel::gis only (for the traffic pipeline's map matching and geodesy); the MTL monitor,
# streams and chronicles use no GIS type, so the kernel can use them for execution monitoring.
kestrel_module(NAME reasoning
  SRCS
    src/symbols.cpp
    src/mtl.cpp
    src/chronicle_parser.cpp
    src/chronicle_engine.cpp
    src/traffic.cpp
    src/event_json.cpp
    src/csv_input.cpp
    src/traffic_gis.cpp
  DEPS kestrel::gis)

# The standard chronicles are compiled in from examples/chronicles/traffic.chron (one source of truth).
set(KESTREL_STD_CHRONICLES ${CMAKE_SOURCE_DIR}/examples/chronicles/traffic.chron)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${KESTREL_STD_CHRONICLES})
file(READ ${KESTREL_STD_CHRONICLES} KESTREL_STD_CHRONICLES_TEXT)
configure_file(src/standard_chronicles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/standard_chronicles.cpp @ONLY)
target_sources(kestrel_reasoning PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/standard_chronicles.cpp)
