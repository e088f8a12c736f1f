# libFuzzer targets for the reasoning parsers. The parser sources are compiled into each fuzzer so they
# get coverage instrumentation. Build: CC=clang CXX=clang++ cmake -DKESTREL_BUILD_FUZZ=ON ...
# The MTL fuzzer reaches the formula limits (nesting depth 128, 16 nested future operators) within its
# 4096-byte inputs; the chronicle fuzzer uses the traffic vocabulary (traffic/src/primitives.cpp).
# (The tracks and matched CSV readers are fuzzed in fuzz/gis: they are gis's.)
set(RS ${CMAKE_SOURCE_DIR}/reasoning/src)
set(KESTREL_REASONING_CORE ${RS}/symbols.cpp ${RS}/mtl.cpp ${RS}/chronicle_parser.cpp ${RS}/chronicle_engine.cpp
    ${CMAKE_SOURCE_DIR}/core/src/input_error.cpp ${CMAKE_SOURCE_DIR}/traffic/src/primitives.cpp)
set(KESTREL_REASONING_FUZZ_INCLUDES ${CMAKE_SOURCE_DIR}/reasoning/include ${CMAKE_SOURCE_DIR}/core/include
    ${CMAKE_SOURCE_DIR}/traffic/include)
kestrel_fuzzer(NAME reasoning_chronicle_fuzzer SRCS chronicle_fuzzer.cpp ${KESTREL_REASONING_CORE})
target_include_directories(reasoning_chronicle_fuzzer PRIVATE ${KESTREL_REASONING_FUZZ_INCLUDES})
kestrel_fuzzer(NAME reasoning_mtl_fuzzer SRCS mtl_fuzzer.cpp ${RS}/mtl.cpp)
target_include_directories(reasoning_mtl_fuzzer PRIVATE ${KESTREL_REASONING_FUZZ_INCLUDES})
