# Training patches of the head-and-shoulders detector (issue "Vision II").
throng_test(throng_vision_patches_tests LABEL unit
  SOURCES unit/vision_patches_test.cpp
  LIBS throng::vision)
