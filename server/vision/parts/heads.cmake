# The S-LBP/SVM head-and-shoulders detector and its trainer (issue "Vision II").
target_sources(throng_vision PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../src/head_detector.cpp
                                     ${CMAKE_CURRENT_LIST_DIR}/../src/head_training.cpp)
# The shipped model is found where content is (throng::paths: installed, or the source tree).
target_link_libraries(throng_vision PRIVATE throng::paths)
# The learned head detector, run by OpenCV's DNN module.
target_sources(throng_vision PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../src/head_cnn.cpp)
