# Generates a 2-minute SUMO rural scenario (two-lane road, one crossing, overtakes of slow trucks on the
# opposite lane), runs `kestrel traffic` on the degraded tracks and scores the events against SUMO's
# ground truth. Thresholds sit just below the figures measured when the test was written (docs/REASONING.md).
# BIAS_MODEL: scenario.py's --bias-model (uav, the default: the thesis' error model; track: an independent
# bias per track, the stress case).
if(NOT BIAS_MODEL)
  set(BIAS_MODEL uav)
endif()
file(MAKE_DIRECTORY ${OUT})
set(ENV{SUMO_HOME} /usr/share/sumo)
execute_process(COMMAND ${PYTHON} ${SCRIPTS}/scenario.py rural ${OUT} --duration 150 --seed 3
                        --bias-model ${BIAS_MODEL}
                RESULT_VARIABLE rc OUTPUT_VARIABLE gen ERROR_VARIABLE gen_err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "scenario generation failed: ${gen_err}")
endif()
execute_process(COMMAND ${KESTREL} traffic --roads ${OUT}/roads.geojson --tracks ${OUT}/tracks.csv
                        --events ${OUT}/events.jsonl
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "kestrel traffic failed: ${err}")
endif()
execute_process(COMMAND ${PYTHON} ${SCRIPTS}/score.py --truth ${OUT}/truth.jsonl --events ${OUT}/events.jsonl
                        --tracks-map ${OUT}/tracks_map.csv --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE score)
message(STATUS "scenario: ${gen}")
message(STATUS "score: ${score}")
string(JSON f_ov GET "${score}" overtake f1)
string(JSON f_turn GET "${score}" turn f1)
string(JSON f_enter GET "${score}" enter_crossing f1)
string(JSON f_leave GET "${score}" leave_crossing f1)
# Measured 2026-12-15 02:50 UTC (reasoning d141a75, gis a2f3c88; degradation 2.5 m per axis since
# 0ad226e; then the only bias model, now `track`): overtake 1.000 (9 true), turn 1.000 (17), enter 0.971,
# leave 0.971; the same at 0374c52 with gis 1ddddc3, and with the default `uav` model at deedac8. Each
# floor allows about one more error than measured.
if(f_ov LESS 0.9 OR f_turn LESS 0.93 OR f_enter LESS 0.93 OR f_leave LESS 0.93)
  message(FATAL_ERROR "F1 below the floor: overtake ${f_ov}, turn ${f_turn}, enter_crossing ${f_enter}, leave_crossing ${f_leave}")
endif()
