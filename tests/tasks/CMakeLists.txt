kestrel_test(NAME tasks_coverage_test SRCS coverage_test.cpp DEPS kestrel::tasks)
kestrel_test(NAME tasks_area_test SRCS area_test.cpp DEPS kestrel::tasks)
kestrel_test(NAME tasks_mission_test SRCS mission_test.cpp DEPS kestrel::tasks LABELS "unit;scenario")
# `kestrel mission run` killed with SIGKILL mid-run (a real child process) leaves no complete-looking
# summary, and a reused output folder keeps nothing of the previous run.
add_test(NAME cli.mission_kill COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mission_kill_cli_test.py $<TARGET_FILE:kestrel>)
set_tests_properties(cli.mission_kill PROPERTIES LABELS "cli" TIMEOUT 400)
kestrel_test(NAME tasks_plan_test SRCS plan_test.cpp DEPS kestrel::tasks)
# `kestrel mission run --plan` / `mission plan` on the shared samples and the bad fixtures (exit 2, nothing flown).
add_test(NAME cli.mission_plan COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/plan_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.mission_plan PROPERTIES LABELS "cli;scenario" TIMEOUT 600)
kestrel_test(NAME tasks_plan_mission_test SRCS plan_mission_test.cpp DEPS kestrel::tasks LABELS "unit;scenario")
# Search and rescue: the scene file, the checks before flying, the partition (fast); the mission flown
# with two UAVs on a report seed (scenario).
kestrel_test(NAME tasks_sar_scene_test SRCS sar_scene_test.cpp DEPS kestrel::tasks)
kestrel_test(NAME tasks_sar_mission_test SRCS sar_mission_test.cpp DEPS kestrel::tasks kestrel::hcsm
             LABELS "unit;scenario")
# `kestrel mission run` as search and rescue: the built-in two-UAV run, the contract (--plan --scene
# --uavs --out) on a shared survey sample, bad scenes refused with exit 2 and nothing flown.
add_test(NAME cli.mission_sar COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sar_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.mission_sar PROPERTIES LABELS "cli" TIMEOUT 300)
# The figures' script on two report seeds (docs/MISSIONS.md has all ten): every target met.
add_test(NAME scenario.sar_figures COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/sar_figures.py
         --kestrel $<TARGET_FILE:kestrel> --seeds 201-202 --check)
set_tests_properties(scenario.sar_figures PROPERTIES LABELS "scenario" TIMEOUT 300)
# The mission chart's failsafes, each triggered by an injected fault or a fence zone (docs/MISSIONS.md).
kestrel_test(NAME tasks_failsafe_test SRCS failsafe_test.cpp DEPS kestrel::tasks kestrel::hcsm LABELS "unit;scenario")
# Building inspection: facade aim and coverage, orbits, building outlines, an inspection flight.
kestrel_test(NAME tasks_inspection_test SRCS inspection_test.cpp DEPS kestrel::tasks LABELS "unit;scenario")
# Resuming a mission that returned early (--resume): progress, what is left, resume.json, two runs.
kestrel_test(NAME tasks_resume_test SRCS resume_test.cpp DEPS kestrel::tasks LABELS "unit;scenario")
# `kestrel mission run --fault / --resume / --building` as a user runs them.
add_test(NAME cli.mission_failsafe COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/failsafe_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.mission_failsafe PROPERTIES LABELS "cli" TIMEOUT 300)
kestrel_test(NAME tasks_traffic_mission_test SRCS traffic_mission_test.cpp DEPS kestrel::tasks kestrel::hcsm)
# `kestrel mission traffic` end to end on a small SUMO scene made at test time (skipped, exit 77, without
# SUMO): the outputs, the tracks read by `kestrel traffic`, bad input exits 2.
add_test(NAME cli.mission_traffic COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/traffic_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.mission_traffic PROPERTIES LABELS "cli;scenario" TIMEOUT 900 SKIP_RETURN_CODE 77)
