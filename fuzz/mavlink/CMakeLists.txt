# libFuzzer target for the MAVLink parser; compiles the codec's sources directly (see fuzz/kernel):
#   cmake --build build-fuzz --target mavlink_parser_fuzzer
#   build-fuzz/fuzz/mavlink/mavlink_parser_fuzzer fuzz/mavlink/corpus -max_total_time=60
kestrel_fuzzer(NAME mavlink_parser_fuzzer
  SRCS parser_fuzzer.cpp ${CMAKE_SOURCE_DIR}/mavlink/src/messages.cpp ${CMAKE_SOURCE_DIR}/mavlink/src/frame.cpp
       ${CMAKE_SOURCE_DIR}/mavlink/src/parser.cpp ${CMAKE_SOURCE_DIR}/mavlink/src/signing.cpp
  DEPS OpenSSL::Crypto)
target_include_directories(mavlink_parser_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/mavlink/include ${CMAKE_SOURCE_DIR}/mavlink/src)
