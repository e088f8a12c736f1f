# libFuzzer targets for the reasoning parsers. The parser sources are compiled into each fuzzer so they
# get coverage instrumentation. Build: CC=clang CXX=clang++ cmake -DKESTREL_BUILD_FUZZ=ON ...
set(RS ${CMAKE_SOURCE_DIR}/reasoning/src)
set(KESTREL_REASONING_CORE ${RS}/symbols.cpp ${RS}/mtl.cpp ${RS}/chronicle_parser.cpp ${RS}/chronicle_engine.cpp
    ${RS}/traffic.cpp)
kestrel_fuzzer(NAME reasoning_chronicle_fuzzer SRCS chronicle_fuzzer.cpp ${KESTREL_REASONING_CORE})
target_include_directories(reasoning_chronicle_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/reasoning/include)
kestrel_fuzzer(NAME reasoning_mtl_fuzzer SRCS mtl_fuzzer.cpp ${RS}/mtl.cpp)
target_include_directories(reasoning_mtl_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/reasoning/include)
kestrel_fuzzer(NAME reasoning_csv_fuzzer SRCS csv_fuzzer.cpp ${RS}/csv_input.cpp)
target_include_directories(reasoning_csv_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/reasoning/include)
