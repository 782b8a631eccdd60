# Semantic LBP features and the canonical window of the head-and-shoulders detector (issue
# "Vision II").
target_sources(throng_vision PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../src/slbp.cpp
                                     ${CMAKE_CURRENT_LIST_DIR}/../src/head_window.cpp)
