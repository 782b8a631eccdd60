# Deploy: where content is found (throng::paths), the install layout, the installed server
# running without the source tree, the .deb's contents, systemd units and Kubernetes manifests.
throng_test(throng_paths_unit_tests LABEL unit
  SOURCES unit/paths_content_dir_test.cpp
  LIBS throng::paths)
