# libFuzzer targets for the kernel's two wire parsers. They compile the parser sources directly so
# that a fuzz build (clang) does not need the whole module graph:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DKESTREL_BUILD_FUZZ=ON -DKESTREL_BUILD_TESTS=OFF
#   cmake --build build-fuzz --target kernel_protocol_fuzzer kernel_frame_fuzzer
#   build-fuzz/fuzz/kernel/kernel_protocol_fuzzer fuzz/kernel/corpus_protocol -max_total_time=60
kestrel_fuzzer(NAME kernel_protocol_fuzzer
  SRCS protocol_fuzzer.cpp ${CMAKE_SOURCE_DIR}/kernel/src/server/protocol.cpp
       ${CMAKE_SOURCE_DIR}/kernel/src/server/auth_limiter.cpp
  DEPS nlohmann_json::nlohmann_json)
target_include_directories(kernel_protocol_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/kernel/include)
kestrel_fuzzer(NAME kernel_frame_fuzzer
  SRCS frame_fuzzer.cpp ${CMAKE_SOURCE_DIR}/kernel/src/link/frame.cpp
  DEPS Boost::headers)
target_include_directories(kernel_frame_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/kernel/include)
