# vision tests (GoogleTest, label unit): camera models and files, geolocation, saliency, renderer,
# calibration; CLI tests of the vision verbs.
kestrel_test(NAME vision_geolocation_test SRCS geolocation_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_camera_test SRCS camera_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_saliency_test SRCS saliency_test.cpp DEPS kestrel::vision nlohmann_json::nlohmann_json)
kestrel_test(NAME vision_render_test SRCS render_test.cpp DEPS kestrel::vision opencv_aruco)
kestrel_test(NAME vision_calibration_test SRCS calibration_test.cpp DEPS kestrel::vision)

# CLI tests of the geometry verbs (label cli): render a scene and calibration views, calibrate on
# the rendered views, geolocate; bad files exit 2 naming the file and what was expected.
if(TARGET kestrel)
  set(VG ${CMAKE_CURRENT_BINARY_DIR}/cli_geo)
  set(VD ${CMAKE_CURRENT_SOURCE_DIR}/data)
  file(MAKE_DIRECTORY ${VG})
  add_test(NAME vision_cli_render
    COMMAND kestrel vision render --scene ${VD}/scene.json --camera ${VD}/thermal.yaml --pose 58.4035,15.6850,150
            --attitude 0,0,20 --ptu 0,90 --frames 2 --velocity-ne 5,0 --out ${VG}/render)
  set_tests_properties(vision_cli_render PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "2 frame\\(s\\)")
  add_test(NAME vision_cli_render_truth COMMAND sh -c "head -1 ${VG}/render/truth.jsonl")
  set_tests_properties(vision_cli_render_truth PROPERTIES LABELS cli DEPENDS vision_cli_render
    PASS_REGULAR_EXPRESSION "\"image\":\"frame_0000.png\".*\"kind\":\"person\"")
  add_test(NAME vision_cli_render_board
    COMMAND kestrel vision render --board chessboard --cols 9 --rows 6 --spacing-m 0.05 --camera ${VD}/colour.yaml
            --views 12 --seed 4 --out ${VG}/board)
  set_tests_properties(vision_cli_render_board PROPERTIES LABELS cli FIXTURES_SETUP vision_board)
  add_test(NAME vision_cli_calibrate
    COMMAND kestrel vision calibrate ${VG}/board --pattern chessboard --cols 9 --rows 6 --spacing-m 0.05
            --name colour --yaml ${VG}/colour_calibrated.yaml --out ${VG}/calib)
  set_tests_properties(vision_cli_calibrate PROPERTIES LABELS cli FIXTURES_REQUIRED vision_board
    PASS_REGULAR_EXPRESSION "\"fx\":8[12][0-9]\\.[0-9]+.*\"rms_px\":0\\.[0-4]")
  add_test(NAME vision_cli_geolocate
    COMMAND kestrel vision geolocate --camera ${VD}/thermal.yaml --pose 58.4035,15.6850,150 --ptu 0,90
            --ground-alt 100 --pixel 319.5,255.5 --pixel 10,10 --out ${VG}/geo)
  set_tests_properties(vision_cli_geolocate PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "\"alt\":100\\.0,.*\"hit\":true,\"lat\":58\\.4035")
  add_test(NAME vision_cli_bad_camera
    COMMAND sh -c "$<TARGET_FILE:kestrel> vision geolocate --camera ${VD}/bad_matrix.yaml --pose 58.4,15.6,150 --pixel 1,1 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_bad_camera PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "bad_matrix.yaml: field 'camera_matrix' must be a 3x3 matrix, got 2x3.*rc=2")
  add_test(NAME vision_cli_bad_scene
    COMMAND sh -c "$<TARGET_FILE:kestrel> vision render --scene ${VD}/bad_scene.json --camera ${VD}/thermal.yaml --pose 58.4,15.68,150 --out ${VG}/bad 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_bad_scene PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "bad_scene.json: objects\\[1\\]: field 'standing' must be true or false.*rc=2")
  add_test(NAME vision_cli_calibrate_not_an_image
    COMMAND sh -c "$<TARGET_FILE:kestrel> vision calibrate ${VD}/scene.json --yaml ${VG}/x.yaml 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_calibrate_not_an_image PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "scene.json: an image file OpenCV can decode.*rc=2")
endif()
if(TARGET kestrel)
  # Eq. 2.14 on the command line: the thermal image centre seen by the colour camera beside it.
  add_test(NAME vision_cli_geolocate_correspond
    COMMAND kestrel vision geolocate --camera ${VD}/thermal.yaml --to ${VD}/colour.yaml --pose 58.4035,15.6850,150
            --ptu 0,90 --ground-alt 100 --pixel 319.5,255.5)
  set_tests_properties(vision_cli_geolocate_correspond PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "\"to_inside\":true,\"to_pixel\":\\[38[0-9]\\.[0-9]+,28[0-9]\\.[0-9]+\\]")
endif()
