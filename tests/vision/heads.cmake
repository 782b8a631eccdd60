# The S-LBP/SVM head detector: model file, window scoring, canonical frame, start-up checks.
throng_test(throng_vision_heads_tests LABEL unit
  SOURCES unit/vision_heads_test.cpp
  LIBS throng::vision nlohmann_json::nlohmann_json)
# The training pipeline: a small model retrained from scratch, determinism, the shipped model.
throng_test(throng_vision_training_tests LABEL scenario
  SOURCES scenario/vision_training_test.cpp
  LIBS throng::vision)
