# The S-LBP/SVM head-and-shoulders detector and its trainer (issue "Vision II").
target_sources(throng_vision PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../src/head_detector.cpp
                                     ${CMAKE_CURRENT_LIST_DIR}/../src/head_training.cpp)
# The shipped model is found in the source tree when the working directory is elsewhere.
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/../src/head_detector.cpp PROPERTIES
  COMPILE_DEFINITIONS THRONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
