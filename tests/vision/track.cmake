# Part "track" of server/vision: calibration, assignment, tracker, throng-calibrate.
throng_test(throng_vision_track_tests LABEL unit
  SOURCES unit/vision_track_calibration_test.cpp unit/vision_track_hungarian_test.cpp
          unit/vision_track_tracker_test.cpp unit/vision_track_calibrate_cli_test.cpp
          unit/vision_size_model_test.cpp
  LIBS throng::vision nlohmann_json::nlohmann_json)
target_compile_definitions(throng_vision_track_tests PRIVATE
  THRONG_CALIBRATE_EXE="$<TARGET_FILE:throng-calibrate>")
add_dependencies(throng_vision_track_tests throng-calibrate)
