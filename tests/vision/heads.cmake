# The S-LBP/SVM head detector: model file, window scoring, canonical frame, start-up checks.
throng_test(throng_vision_heads_tests LABEL unit
  SOURCES unit/vision_heads_test.cpp
  LIBS throng::vision nlohmann_json::nlohmann_json)
# The training pipeline: a small model retrained from scratch, determinism, the shipped model.
throng_test(throng_vision_training_tests LABEL scenario
  SOURCES scenario/vision_training_test.cpp
  LIBS throng::vision)
# The learned head detector: the shipped network against PyTorch, start-up errors, config,
# scale, synthetic frames.
throng_test(throng_vision_head_cnn_tests LABEL unit
  SOURCES unit/vision_head_cnn_test.cpp
  LIBS throng::vision nlohmann_json::nlohmann_json)
# The head network's trainer, end to end on a few frames (skips without PyTorch).
add_test(NAME HeadCnnTrainingRunsAndTheLossFalls
         COMMAND ${CMAKE_CURRENT_LIST_DIR}/head_cnn_train_smoke.sh
                 $<TARGET_FILE:throng-export-synthetic> ${PROJECT_SOURCE_DIR})
set_tests_properties(HeadCnnTrainingRunsAndTheLossFalls PROPERTIES LABELS scenario
                     SKIP_RETURN_CODE 77 TIMEOUT 600)
