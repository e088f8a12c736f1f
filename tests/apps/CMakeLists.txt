# CLI tests: run the real `kestrel` binary on fixtures and check exit status, output and files.
add_test(NAME cli.mission_run
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mission_cli_test.sh $<TARGET_FILE:kestrel> ${KESTREL_SHARED_DATA})
add_test(NAME cli.usage
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/usage_cli_test.sh $<TARGET_FILE:kestrel>)
set_tests_properties(cli.mission_run PROPERTIES LABELS "cli;scenario")
set_tests_properties(cli.usage PROPERTIES LABELS "cli;unit")
add_test(NAME cli.install
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/install/run_install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
          ${KESTREL_SHARED_DATA})
set_tests_properties(cli.install PROPERTIES LABELS "cli;install" TIMEOUT 900)
add_test(NAME cli.version COMMAND $<TARGET_FILE:kestrel> --version)
set_tests_properties(cli.version PROPERTIES LABELS "cli;unit" PASS_REGULAR_EXPRESSION "^kestrel [0-9]+\\.[0-9]+\\.[0-9]+ ")
