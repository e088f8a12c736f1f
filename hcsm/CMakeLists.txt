# hcsm: SCXML statechart interpreter — loader, W3C algorithm, native/null/ecmascript datamodels,
# tracing and DOT export, the BasicHTTP Event I/O Processor. Depends on pugixml (XML), Duktape
# (ECMAScript), nlohmann-json (JSON values) and Boost.Beast/Asio (HTTP, confined to src/http.cpp).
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
  PRIVATE_DEPS ${KESTREL_PUGIXML} Duktape::duktape nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
