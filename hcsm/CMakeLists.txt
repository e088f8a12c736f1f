# hcsm: SCXML statechart interpreter — loader, W3C algorithm, native/null/ecmascript datamodels,
# tracing and DOT export, the BasicHTTP Event I/O Processor. Depends on pugixml (XML), Duktape
# (ECMAScript: compiled into this library from Debian's source, cmake/KestrelDeps.cmake), nlohmann-json (JSON values) and Boost.Beast/Asio (HTTP, confined to src/http.cpp).
if(TARGET pugixml::pugixml)
  set(KESTREL_PUGIXML pugixml::pugixml)
else()
  set(KESTREL_PUGIXML pugixml)
endif()
kestrel_module(NAME hcsm
  SRCS src/value.cpp src/loader.cpp src/loader_content.cpp src/loader_resolve.cpp src/chart.cpp
       src/session.cpp src/session_microstep.cpp src/session_content.cpp src/interpreter.cpp src/trace.cpp
       src/native/compiler.cpp src/native/eval.cpp src/native_datamodel.cpp src/ecma_datamodel.cpp src/script.cpp src/golden.cpp
       src/dot.cpp src/http.cpp src/ecma_budget.cpp src/file_access.cpp src/declared_bindings.cpp
  DEPS kestrel::core
  PRIVATE_DEPS ${KESTREL_PUGIXML} nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
# Duktape's objects are part of this library (its budget hook, kestrel_duk_budget_check, is defined
# in src/ecma_budget.cpp); its headers are the configured copies in the build tree, not /usr/include,
# and only the datamodel that includes them sees them.
target_sources(kestrel_hcsm PRIVATE $<TARGET_OBJECTS:kestrel_duktape>)
set_property(SOURCE src/ecma_datamodel.cpp APPEND PROPERTY COMPILE_OPTIONS -isystem ${KESTREL_DUKTAPE_DIR})
target_link_libraries(kestrel_hcsm PRIVATE m)
