# throng_paths: where shipped content (scenes, vision configs, the head model) is found, for a
# binary run from its build tree and for an installed one alike (docs/operations.md). The
# standard library only, so that every executable and library can use it.
add_library(throng_paths src/content_dir.cpp)
add_library(throng::paths ALIAS throng_paths)
target_include_directories(throng_paths PUBLIC include)
# The last place searched: the source tree's content/, for binaries that were never installed.
target_compile_definitions(throng_paths PRIVATE THRONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
throng_target_defaults(throng_paths)
