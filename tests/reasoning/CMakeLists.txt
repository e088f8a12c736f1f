# reasoning tests: the stream-reasoning core (MTL, chronicles, streams; also run under ASan/UBSan in CI)
# and the chronicle CLI. The traffic pipeline's tests are in tests/traffic.
kestrel_test(NAME reasoning_mtl_test SRCS mtl_test.cpp DEPS kestrel::reasoning)
kestrel_test(NAME reasoning_chronicle_test SRCS chronicle_parser_test.cpp chronicle_engine_test.cpp
  DEPS kestrel::reasoning kestrel::traffic)
kestrel_test(NAME reasoning_stream_test SRCS stream_test.cpp DEPS kestrel::reasoning)

set(R ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_test(NAME reasoning_cli_chronicle_check_ok
  COMMAND kestrel chronicle check ${CMAKE_SOURCE_DIR}/examples/chronicles/traffic.chron)
set_tests_properties(reasoning_cli_chronicle_check_ok PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "traffic.chron: ok, 8 chronicles: .*overtake")
add_test(NAME reasoning_cli_chronicle_check_error COMMAND kestrel chronicle check ${R}/bad.chron)
set_tests_properties(reasoning_cli_chronicle_check_error PROPERTIES LABELS cli WILL_FAIL TRUE)
add_test(NAME reasoning_cli_chronicle_check_error_message COMMAND kestrel chronicle check ${R}/bad.chron)
set_tests_properties(reasoning_cli_chronicle_check_error_message PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "bad.chron:4:9: unknown event 'behnd_end'")
# MTL limits through a real `kestrel mission run` process: 50,000 nested `!` / `(` (a segfault before),
# and a rule with `always` nested 60 deep.
add_test(NAME reasoning_cli_mtl_limits
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mtl_limits_cli_test.sh $<TARGET_FILE:kestrel> ${CMAKE_CURRENT_BINARY_DIR}/mtl_limits)
set_tests_properties(reasoning_cli_mtl_limits PROPERTIES LABELS cli TIMEOUT 300)
