# Deploy: where content is found (throng::paths), the install layout, the installed server
# running without the source tree, the .deb's contents, systemd units and Kubernetes manifests.
throng_test(throng_paths_unit_tests LABEL unit
  SOURCES unit/paths_content_dir_test.cpp
  LIBS throng::paths)

# Install and package the build itself (every installed target must be built: the tests run
# after a full build). Both write the configured units into the build tree: never at once.
add_test(NAME DeployInstallLayout
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/install_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(DeployInstallLayout PROPERTIES LABELS deploy TIMEOUT 300
                     RESOURCE_LOCK throng_install_stage)
# Packages are made from release builds: a sanitizer build's would ship nothing, and packing
# its binaries (debug info, ~70 s on 2 cores) would only cost CI time.
if(NOT THRONG_SANITIZE)
  add_test(NAME DeployDebianPackages
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/package_test.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(DeployDebianPackages PROPERTIES LABELS deploy TIMEOUT 300
                       RESOURCE_LOCK throng_install_stage SKIP_RETURN_CODE 77)
else()
  message(STATUS "tests: sanitizer build, the .deb packages are tested in release builds only")
endif()

# deploy/k8s: YAML (python3-yaml), the scripts, start-server.sh against a fake Agones SDK.
find_program(THRONG_PYTHON3 python3)
if(THRONG_PYTHON3)
  add_test(NAME DeployAgonesManifests
           COMMAND ${THRONG_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/manifests_test.py
                   ${PROJECT_SOURCE_DIR} $<TARGET_FILE:throng-server>)
  set_tests_properties(DeployAgonesManifests PROPERTIES LABELS deploy TIMEOUT 120
                       SKIP_RETURN_CODE 77)
else()
  message(STATUS "tests: no python3, deploy/k8s manifests not checked")
endif()
