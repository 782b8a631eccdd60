cmake_minimum_required(VERSION 3.25)
project(throng VERSION 0.1.0 LANGUAGES CXX)

# Throng: camera-tracked people leading a simulated crowd. One build for every module; each
# module is a library target with its own tests (see README.md, docs/).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(THRONG_WERROR "Treat warnings as errors" OFF)
option(THRONG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(THRONG_NATIVE "Tune for this machine's CPU (-march=native)" ON)
option(THRONG_BUILD_TESTS "Build tests" ${PROJECT_IS_TOP_LEVEL})
option(THRONG_BUILD_BENCHMARKS "Build benchmarks" ${PROJECT_IS_TOP_LEVEL})

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ThrongTargets)

find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Asio (header-only)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio video calib3d highgui ml dnn)

add_subdirectory(protocol)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(content)

include(ThrongInstall)    # cmake --install layout, /etc/throng, systemd units (docs/operations.md)
include(ThrongPackaging)  # cpack -G DEB: throng-server and throng-client packages

if(THRONG_BUILD_TESTS OR THRONG_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()
