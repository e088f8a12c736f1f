# hcsm: SCXML statechart interpreter — loader, W3C algorithm, native/null/ecmascript datamodels,
# tracing and DOT export. Depends on pugixml (XML), Duktape (ECMAScript) and nlohmann-json (JSON values).
if(TARGET pugixml::pugixml)
  set(KESTREL_PUGIXML pugixml::pugixml)
else()
  set(KESTREL_PUGIXML pugixml)
endif()
kestrel_module(NAME hcsm
  SRCS src/value.cpp src/loader.cpp src/chart.cpp src/session.cpp src/interpreter.cpp src/trace.cpp
       src/native/compiler.cpp src/native/eval.cpp src/native_datamodel.cpp src/ecma_datamodel.cpp src/script.cpp src/golden.cpp
       src/dot.cpp
  PRIVATE_DEPS ${KESTREL_PUGIXML} Duktape::duktape nlohmann_json::nlohmann_json)
