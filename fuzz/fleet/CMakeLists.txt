# libFuzzer target for the fleet bus's payload decoder and the track kind's data (docs/FLEET.md). It compiles the codec's
# sources directly, so a fuzz build needs neither libmosquitto nor the module graph:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DKESTREL_BUILD_FUZZ=ON -DKESTREL_BUILD_TESTS=OFF
#   cmake --build build-fuzz --target fleet_payload_fuzzer
#   build-fuzz/fuzz/fleet/fleet_payload_fuzzer fuzz/fleet/corpus -max_total_time=60
kestrel_fuzzer(NAME fleet_payload_fuzzer
  SRCS payload_fuzzer.cpp ${CMAKE_SOURCE_DIR}/fleet/src/message.cpp ${CMAKE_SOURCE_DIR}/fleet/src/topics.cpp
       ${CMAKE_SOURCE_DIR}/fleet/src/track.cpp
       ${CMAKE_SOURCE_DIR}/core/src/input_error.cpp
  DEPS nlohmann_json::nlohmann_json)
target_include_directories(fleet_payload_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/fleet/include ${CMAKE_SOURCE_DIR}/core/include)
