# Golden test of `kestrel traffic` (tests/traffic): a car overtakes a truck on a two-lane road and is restarted by the
# tracker under a new id mid-way; the output must hold exactly one overtake with the right cars and the
# car's two tracks, and the summary must report the relink.
execute_process(COMMAND ${KESTREL} traffic --roads ${DATA}/road.geojson --tracks ${DATA}/overtake_tracks.csv
                        --explain
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "kestrel traffic failed (${rc}): ${err}")
endif()
string(REGEX MATCHALL "\"type\":\"overtake\"[^\n]*" overtakes "${out}")
list(LENGTH overtakes n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one overtake, got ${n}:\n${out}")
endif()
if(NOT overtakes MATCHES "\"overtaker\":{\"car\":\"2\",\"tracks\":\\[\"2\",\"3\"\\]}")
  message(FATAL_ERROR "wrong overtaker: ${overtakes}")
endif()
if(NOT overtakes MATCHES "\"overtaken\":{\"car\":\"1\",\"tracks\":\\[\"1\"\\]},\"road\":\"main\",\"lat\":58.41082[0-9]*,\"lon\":15.62596[0-9]*,\"because\":\\[{\"type\":\"behind_end\"")
  message(FATAL_ERROR "wrong overtaken car, road, place (lat, lon) or explanation: ${overtakes}")
endif()
if(NOT err MATCHES "\"relinks\":1")
  message(FATAL_ERROR "expected one relink in the summary: ${err}")
endif()
