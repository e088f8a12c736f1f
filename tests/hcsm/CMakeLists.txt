# hcsm tests: unit tests (also run under ASan/UBSan), the conformance suites (label `conformance`)
# and CLI golden tests (label `cli`).
kestrel_test(NAME hcsm_value_test SRCS value_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_expression_test SRCS native/expression_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_loader_test SRCS loader_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_interpreter_test SRCS interpreter_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_mission_test SRCS mission_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_w3c_test SRCS conformance/w3c_test.cpp DEPS kestrel::hcsm LABELS conformance)
kestrel_test(NAME hcsm_scion_test SRCS conformance/scion_test.cpp DEPS kestrel::hcsm LABELS conformance)
kestrel_test(NAME hcsm_allocation_test SRCS allocation_test.cpp DEPS kestrel::hcsm)
target_include_directories(hcsm_allocation_test PRIVATE ${CMAKE_SOURCE_DIR}/bench/hcsm)
kestrel_test(NAME hcsm_golden_test SRCS golden_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_ecma_budget_test SRCS ecma_budget_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_http_test SRCS http_test.cpp DEPS kestrel::hcsm Boost::headers Threads::Threads)
kestrel_test(NAME hcsm_declared_bindings_test SRCS declared_bindings_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_flight_node_bindings_test SRCS flight_node_bindings_test.cpp DEPS kestrel::hcsm kestrel::kernel)
# Issue 19 items 6-8. Before the fixes the regular expression ran for minutes, the string took 1 GiB
# and the 200k-state chart loaded for minutes: a TIMEOUT makes such a regression fail, not hang.
kestrel_test(NAME hcsm_security_test SRCS security_test.cpp DEPS kestrel::hcsm)
set(security_timeouts "${CMAKE_CURRENT_BINARY_DIR}/hcsm_security_test_timeouts.cmake")
file(WRITE "${security_timeouts}"
  "foreach(name IN LISTS hcsm_security_test_TESTS)\n"
  "  set_tests_properties(\"\${name}\" PROPERTIES TIMEOUT 60)\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${security_timeouts}")

# CLI golden tests: the `kestrel hcsm` contract, exit statuses and outputs.
if(TARGET kestrel)
  set(HCSM_FIX ${CMAKE_CURRENT_SOURCE_DIR})
  function(hcsm_cli name rc)
    cmake_parse_arguments(C "" "GOLDEN;STDERR_REGEX" "ARGS" ${ARGN})
    set(extra "")
    if(C_GOLDEN)
      list(APPEND extra -DGOLDEN=${HCSM_FIX}/cli/${C_GOLDEN})
    endif()
    if(C_STDERR_REGEX)
      list(APPEND extra "-DSTDERR_REGEX=${C_STDERR_REGEX}")
    endif()
    # The command travels as one -D value with '|' between words (a ';' list would be split by
    # add_test, an escaped one arrives with its backslashes); run_cli.cmake splits it again.
    string(REPLACE ";" "|" cmd "$<TARGET_FILE:kestrel>;hcsm;${C_ARGS}")
    add_test(NAME hcsm_cli_${name}
             COMMAND ${CMAKE_COMMAND} "-DCMD=${cmd}" -DEXPECT_RC=${rc} ${extra} -P ${HCSM_FIX}/cli/run_cli.cmake
             WORKING_DIRECTORY ${HCSM_FIX})
    set_tests_properties(hcsm_cli_${name} PROPERTIES LABELS cli)
  endfunction()
  hcsm_cli(run_traffic 0 GOLDEN run_traffic.out
           ARGS run golden/traffic_light.scxml --events golden/traffic_light.events.json)
  hcsm_cli(run_invoke_max_time 0 GOLDEN run_parent_child.out
           ARGS run golden/parent_child.scxml --max-time 10)
  hcsm_cli(run_bad_chart 2 STDERR_REGEX "bad_chart.scxml:4:[0-9]+: no state with id 'nowhere'"
           ARGS run cli/bad_chart.scxml)
  hcsm_cli(run_bad_script 2 STDERR_REGEX "bad_script.json:2:[0-9]+: JSON"
           ARGS run golden/traffic_light.scxml --events cli/bad_script.json)
  hcsm_cli(run_bad_option 2 ARGS run golden/traffic_light.scxml --frobnicate)
  hcsm_cli(run_http_self 0 GOLDEN run_http_self.out ARGS run cli/http_self.scxml --http)
  hcsm_cli(run_http_absent 0 GOLDEN run_http_absent.out ARGS run cli/http_self.scxml)
  hcsm_cli(check_lint 0 GOLDEN check_lint.out ARGS check cli/lint.scxml)
  hcsm_cli(check_strict 1 ARGS check cli/lint.scxml --strict)
  hcsm_cli(check_invalid 2 ARGS check cli/bad_chart.scxml)
  hcsm_cli(dot_step 0 GOLDEN dot_parent_child.out
           ARGS dot golden/parent_child.scxml --trace golden/parent_child.trace.jsonl --step 1)
  hcsm_cli(test_golden 0 ARGS test golden)
  # The shipped charts: each validates with its declared bindings, has a golden trace of a scripted
  # run (host calls recorded as "calls"), and a mission's trace can be drawn on its chart.
  foreach(chart kernel/charts/flight_modes kernel/charts/deliberative_node kernel/charts/vision_node
                tasks/charts/push_button_mission tasks/charts/traffic_watch)
    get_filename_component(name ${chart} NAME)
    hcsm_cli(check_shipped_${name} 0 ARGS check ${CMAKE_SOURCE_DIR}/${chart}.scxml)
  endforeach()
  hcsm_cli(test_shipped 0 ARGS test shipped --charts ${CMAKE_SOURCE_DIR}/kernel/charts
                                            --charts ${CMAKE_SOURCE_DIR}/tasks/charts)
  # The mission chart's failsafes, scripted (the scenarios are tests/tasks/failsafe_test.cpp).
  hcsm_cli(test_mission_failsafes 0 ARGS test shipped/failsafes --charts ${CMAKE_SOURCE_DIR}/tasks/charts)
  hcsm_cli(dot_mission_run 0 GOLDEN dot_mission_run.out
           ARGS dot ${CMAKE_SOURCE_DIR}/tasks/charts/push_button_mission.scxml --trace shipped/push_button_mission.trace.jsonl)
  hcsm_cli(check_self_invoke 1 ARGS check security/bad_self_invoke.scxml)
  hcsm_cli(check_data_outside 2 STDERR_REGEX "bad_data_passwd.scxml:5:[0-9]+: .*outside the folders a chart may read"
           ARGS check security/bad_data_passwd.scxml)
  hcsm_cli(run_data_allowed_root 0 ARGS run security/bad_data_passwd.scxml --allow-root /etc)
  # issue 19 item 7: a backtracking regex without groups under `hcsm run --max-time 1`: 18.8 s before
  # (Duktape's own 1e9-step limit), 0.23 s now; the TIMEOUT (generous) fails the regression.
  hcsm_cli(run_regex_nogroup 0 GOLDEN run_regex_nogroup.out
           ARGS run security/regex_backtracking_nogroup.scxml --max-time 1)
  set_tests_properties(hcsm_cli_run_regex_nogroup PROPERTIES TIMEOUT 10)
  # issue 19: a chart that keeps itself busy at one virtual instant (hcsm_loader_fuzzer's input) ran
  # for ever; it halts now, naming the state and the event, exit 1 (the TIMEOUT fails a regression).
  hcsm_cli(run_busy_halts 1 STDERR_REGEX "busy_livelock_resend.scxml: halted: 1000000 microsteps at t=0.000 s .*state\\(s\\) \\[out\\], event 'baco'"
           ARGS run security/busy_livelock_resend.scxml --max-time 1)
  set_tests_properties(hcsm_cli_run_busy_halts PROPERTIES TIMEOUT 60)
  hcsm_cli(run_bad_arity 2 STDERR_REGEX "takeoff\\(\\) takes 1 argument, not 2"
           ARGS run cli/bad_arity.scxml --bindings ${CMAKE_SOURCE_DIR}/kernel/charts/flight_modes.bindings.json)
  hcsm_cli(run_undeclared_event 2 STDERR_REGEX "sends 'ufo.sighted', which the host does not declare"
           ARGS run ${CMAKE_SOURCE_DIR}/kernel/charts/flight_modes.scxml --events cli/undeclared_event.json)
  add_test(NAME hcsm_cli_check_all_charts
           COMMAND bash ${HCSM_FIX}/cli/check_all_charts.sh $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
  find_program(KESTREL_GRAPHVIZ_DOT dot)
  if(NOT KESTREL_GRAPHVIZ_DOT)
    set(KESTREL_GRAPHVIZ_DOT "dot-not-found:install-graphviz(scripts/setup.sh)")
  endif()
  add_test(NAME hcsm_cli_dot_renders
           COMMAND bash ${HCSM_FIX}/cli/render_charts.sh $<TARGET_FILE:kestrel> ${KESTREL_GRAPHVIZ_DOT} ${CMAKE_SOURCE_DIR})
  set_tests_properties(hcsm_cli_check_all_charts hcsm_cli_dot_renders PROPERTIES LABELS cli)
  hcsm_cli(bench_ring 0 ARGS bench golden/traffic_light.scxml --events golden/traffic_light.events.json --repeat 3)
endif()
