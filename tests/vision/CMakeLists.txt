# vision tests (GoogleTest, label unit): camera models and files, geolocation, saliency, renderer,
# calibration; CLI tests of the vision verbs.
kestrel_test(NAME vision_geolocation_test SRCS geolocation_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_camera_test SRCS camera_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_saliency_test SRCS saliency_test.cpp DEPS kestrel::vision nlohmann_json::nlohmann_json)
kestrel_test(NAME vision_render_test SRCS render_test.cpp DEPS kestrel::vision opencv_aruco)
kestrel_test(NAME vision_calibration_test SRCS calibration_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_tracker_test SRCS tracker_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_tracker_identity_test SRCS tracker_identity_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_fcd_test SRCS fcd_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_body_filter_test SRCS body_filter_test.cpp DEPS kestrel::vision)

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
    PASS_REGULAR_EXPRESSION "bad_matrix.yaml:5: field 'camera_matrix' must be a 3x3 matrix, got 2x3.*rc=2")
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

# vision tests (detection half): image readers, thermal imagery, META.csv, the detectors, and the
# `kestrel vision detect` contract on HIT-UAV's held-out frames (scored by scripts/vision/score.py).
# F1 floors a little under the figures measured on the 18 test frames (docs/VISION.md).
set(KESTREL_VISION_PERSON_F1_FLOOR 0.62)  # measured 0.646 (sep8 net, session 10)
set(KESTREL_VISION_CAR_F1_FLOOR 0.55)  # measured 0.598
set(KESTREL_VISION_THESIS_PERSON_F1_FLOOR 0.015)  # measured 0.026
kestrel_test(NAME vision_image_io_test SRCS image_io_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_thermal_test SRCS thermal_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_detect_test SRCS detect_test.cpp DEPS kestrel::vision opencv_videoio)
# The Haar confirmation test reads OpenCV's pedestrian video from Debian's opencv-doc.
target_compile_definitions(vision_detect_test PRIVATE KESTREL_OPENCV_SAMPLES="/usr/share/doc/opencv-doc/examples/data")
kestrel_test(NAME vision_hituav_tracking_test SRCS hituav_tracking_test.cpp DEPS kestrel::vision)

if(TARGET kestrel)
  set(V ${CMAKE_CURRENT_BINARY_DIR}/cli)
  file(MAKE_DIRECTORY ${V})
  set(HIT ${KESTREL_SHARED_DATA}/thermal/hit-uav)
  set(VD ${CMAKE_CURRENT_SOURCE_DIR}/data)
  set(SCORE /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/vision/score.py)
  # The contract on HIT-UAV's 18 held-out test frames (never trained or chosen on), then scored at
  # IoU >= 0.3 against their VOC boxes. Floors sit a little under the figures measured (docs/VISION.md).
  add_test(NAME vision_cli_detect_learned
    COMMAND kestrel vision detect --thermal ${HIT}/JPEGImages --meta ${VD}/hituav_test_meta.csv
            --out ${V}/learned.jsonl --overlay ${V}/overlay_learned)
  set_tests_properties(vision_cli_detect_learned PROPERTIES LABELS cli FIXTURES_SETUP vision_learned
    PASS_REGULAR_EXPRESSION "18 frames.*learned method.*\n[0-9.]+ frames/s\n$")
  add_test(NAME vision_score_learned
    COMMAND ${SCORE} ${V}/learned.jsonl ${HIT}/Annotations --min person=${KESTREL_VISION_PERSON_F1_FLOOR}
            --min car=${KESTREL_VISION_CAR_F1_FLOOR})
  set_tests_properties(vision_score_learned PROPERTIES LABELS cli FIXTURES_REQUIRED vision_learned)
  add_test(NAME vision_cli_detect_thesis
    COMMAND kestrel vision detect --method thesis --thermal ${HIT}/JPEGImages --meta ${VD}/hituav_test_meta.csv
            --out ${V}/thesis.jsonl)
  set_tests_properties(vision_cli_detect_thesis PROPERTIES LABELS cli FIXTURES_SETUP vision_thesis)
  add_test(NAME vision_score_thesis
    COMMAND ${SCORE} ${V}/thesis.jsonl ${HIT}/Annotations --min person=${KESTREL_VISION_THESIS_PERSON_F1_FLOOR})
  set_tests_properties(vision_score_thesis PROPERTIES LABELS cli FIXTURES_REQUIRED vision_thesis)
  # Radiometric frames through the same command (read in degrees C).
  add_test(NAME vision_cli_detect_flir
    COMMAND kestrel vision detect --method thesis --thermal ${KESTREL_SHARED_DATA}/thermal/flir-radiometric --out ${V}/flir.jsonl)
  set_tests_properties(vision_cli_detect_flir PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "5 frames")

  # Bad input: exit 2 naming the file and what was expected; the output is not written.
  set(K $<TARGET_FILE:kestrel>)
  set(ONE ${HIT}/JPEGImages/0_60_70_0_06614.jpg)
  add_test(NAME vision_cli_bad_non_image
    COMMAND sh -c "${K} vision detect --thermal ${VD}/not_an_image.jpg --out ${V}/bad1.jsonl 2>&1; echo rc=$?; test -e ${V}/bad1.jsonl && echo written")
  set_tests_properties(vision_cli_bad_non_image PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "not_an_image.jpg: a PNG or JPEG image.*rc=2\n$")
  add_test(NAME vision_cli_bad_truncated_jpeg
    COMMAND sh -c "head -c 20000 ${ONE} > ${V}/truncated.jpg; ${K} vision detect --thermal ${V}/truncated.jpg --out ${V}/bad2.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_bad_truncated_jpeg PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "truncated.jpg: a complete JPEG ending in an EOI marker.*rc=2")
  add_test(NAME vision_cli_bad_16bit_png
    COMMAND sh -c "${K} vision detect --thermal ${KESTREL_SHARED_DATA}/thermal/flir-radiometric/raw16/IR_moving_car.raw16.png --out ${V}/bad3.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_bad_16bit_png PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "IR_moving_car.raw16.png: an 8-bit image, got 16 bits per sample.*rc=2")
  add_test(NAME vision_cli_bad_huge_header
    COMMAND sh -c "${K} vision detect --thermal ${VD}/huge_header.png --out ${V}/bad4.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_bad_huge_header PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "huge_header.png: an image of at most 8192 x 8192 pixels.*the header says 100000 x 100000.*rc=2")
  add_test(NAME vision_cli_bad_meta_missing_image
    COMMAND sh -c "${K} vision detect --thermal ${ONE} --meta ${VD}/meta_missing.csv --out ${V}/bad5.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_bad_meta_missing_image PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "meta_missing.csv:3:1: column image: one of the --thermal frames; no frame 'no_such_frame.jpg'.*rc=2")
  add_test(NAME vision_cli_bad_method
    COMMAND sh -c "${K} vision detect --thermal ${ONE} --method yolo --out ${V}/bad6.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_bad_method PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "learned or thesis.*rc=2")
endif()

# Markers (issue 17): detection on the real ArUco / AprilTag photos against their gold corners, pose,
# boards, the marker map built and optimised on rendered frames, and the `kestrel vision markers` CLI.
kestrel_test(NAME vision_markers_test SRCS markers_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_markers_map_test SRCS markers_map_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_markers_io_test SRCS markers_io_test.cpp DEPS kestrel::vision opencv_videoio opencv_imgcodecs nlohmann_json::nlohmann_json)

# The `kestrel vision markers` contract (label cli): the real photos with the tutorial's calibration,
# a rendered video (made by markers_make_video in the test's folder), and bad input — a calibration
# with the wrong matrix size, an unknown dictionary, a truncated video, a non-image — exit 2 naming
# the file and what was expected, the output not written.
if(TARGET kestrel)
  add_executable(vision_markers_make_video markers_make_video.cpp)
  target_link_libraries(vision_markers_make_video PRIVATE kestrel::vision opencv_videoio opencv_imgcodecs opencv_calib3d kestrel_warnings)
  set(VM ${CMAKE_CURRENT_BINARY_DIR}/cli_markers)
  set(AR ${KESTREL_SHARED_DATA}/aruco)
  set(K $<TARGET_FILE:kestrel>)
  file(MAKE_DIRECTORY ${VM})
  add_test(NAME vision_cli_markers_make_video COMMAND vision_markers_make_video ${VM})
  set_tests_properties(vision_cli_markers_make_video PROPERTIES LABELS cli FIXTURES_SETUP vision_markers_video)
  add_test(NAME vision_cli_markers_photos
    COMMAND sh -c "${K} vision markers ${AR}/singlemarkersoriginal.jpg ${AR}/choriginal.jpg --camera ${AR}/tutorial_camera_params.yml --dict DICT_6X6_250 --size-m 0.05 --out ${VM}/photos.jsonl --overlay ${VM}/overlay && head -1 ${VM}/photos.jsonl && test -s ${VM}/overlay/singlemarkersoriginal.png && echo overlay-ok")
  set_tests_properties(vision_cli_markers_photos PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "2 frame\\(s\\), 23 marker\\(s\\).*\\{\"image\":\"singlemarkersoriginal.jpg\",\"markers\":\\[\\{[^}]*\"corners\":\\[\\[297\\.[0-9]+,18[45]\\.[0-9]+\\],.*\"id\":23,\"reprojection_px\":0\\.[0-9]+,\"rvec\":\\[[-0-9.]+,[-0-9.]+,[-0-9.]+\\],\"tvec\":\\[[-0-9.]+,[-0-9.]+,0\\.8[0-9]+\\]\\}.*overlay-ok")
  add_test(NAME vision_cli_markers_video
    COMMAND sh -c "${K} vision markers ${VM}/markers.avi ${VM}/frame.png --camera ${VM}/camera.yml --dict DICT_6X6_250 --size-m 0.1 --out ${VM}/video.jsonl --map-out ${VM}/map.json && sed -n 10p ${VM}/video.jsonl && grep -c '\"id\":42' ${VM}/video.jsonl && grep -c '\"origin_id\"' ${VM}/map.json")
  set_tests_properties(vision_cli_markers_video PROPERTIES LABELS cli FIXTURES_REQUIRED vision_markers_video
    PASS_REGULAR_EXPRESSION "11 frame\\(s\\), 22 marker\\(s\\).*marker map: 2 marker\\(s\\) from [0-9]+ frame\\(s\\).*\"image\":\"markers.avi#9\".*\n11\n1\n$")
  add_test(NAME vision_cli_markers_bad_camera
    COMMAND sh -c "printf '%%YAML:1.0\\ncamera_matrix: !!opencv-matrix\\n   rows: 2\\n   cols: 3\\n   dt: d\\n   data: [ 600., 0., 320., 0., 600., 240. ]\\n' > ${VM}/bad_camera.yml; ${K} vision markers ${AR}/singlemarkersoriginal.jpg --camera ${VM}/bad_camera.yml --dict DICT_6X6_250 --size-m 0.05 --out ${VM}/bad1.jsonl 2>&1; echo rc=$?; test -e ${VM}/bad1.jsonl && echo written")
  set_tests_properties(vision_cli_markers_bad_camera PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "bad_camera.yml:2: field 'camera_matrix' must be a 3x3 matrix, got 2x3.*rc=2\n$")
  add_test(NAME vision_cli_markers_bad_dict
    COMMAND sh -c "${K} vision markers ${AR}/singlemarkersoriginal.jpg --camera ${AR}/tutorial_camera_params.yml --dict DICT_6X6_2500 --size-m 0.05 --out ${VM}/bad2.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_markers_bad_dict PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "--dict: a marker dictionary named as OpenCV's \\(DICT_4X4_50, .*DICT_APRILTAG_36h11\\), got 'DICT_6X6_2500'.*rc=2")
  add_test(NAME vision_cli_markers_truncated_video
    COMMAND sh -c "head -c 60000 ${VM}/markers.avi > ${VM}/truncated.avi; ${K} vision markers ${VM}/truncated.avi --camera ${VM}/camera.yml --dict DICT_6X6_250 --size-m 0.1 --out ${VM}/bad3.jsonl 2>&1; echo rc=$?; test -e ${VM}/bad3.jsonl && echo written")
  set_tests_properties(vision_cli_markers_truncated_video PROPERTIES LABELS cli FIXTURES_REQUIRED vision_markers_video
    PASS_REGULAR_EXPRESSION "truncated.avi: a complete video of the 10 frames its header announces; the data ends after frame [0-9].*rc=2\n$")
  add_test(NAME vision_cli_markers_not_an_image
    COMMAND sh -c "printf 'not an image at all' > ${VM}/notes.txt; ${K} vision markers ${VM}/notes.txt --camera ${AR}/tutorial_camera_params.yml --dict DICT_6X6_250 --size-m 0.05 --out ${VM}/bad4.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_markers_not_an_image PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "notes.txt: a PNG or JPEG image, or a video OpenCV's FFmpeg backend can open.*rc=2")
  add_test(NAME vision_cli_markers_truncated_jpeg
    COMMAND sh -c "head -c 30000 ${AR}/singlemarkersoriginal.jpg > ${VM}/cut.jpg; ${K} vision markers ${VM}/cut.jpg --camera ${AR}/tutorial_camera_params.yml --dict DICT_6X6_250 --size-m 0.05 --out ${VM}/bad5.jsonl 2>&1; echo rc=$?")
  set_tests_properties(vision_cli_markers_truncated_jpeg PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "cut.jpg: a complete JPEG ending in an EOI marker.*rc=2")
endif()

# The YAML reader behind camera and dictionary files (an internal header of vision/src).
kestrel_test(NAME vision_yaml_subset_test SRCS yaml_subset_test.cpp DEPS kestrel::vision)
target_include_directories(vision_yaml_subset_test PRIVATE ${CMAKE_SOURCE_DIR}/vision/src)
