# The header-only core's unit tests, the motion-compensation and frontend-stage benchmarks for aarch64
# (scripts/aarch64.sh: cross-compiled, run under qemu-user). A project of its own: the rest
# of efio needs Ceres and more of OpenCV than an arm64 cross set-up needs to install.
cmake_minimum_required(VERSION 3.21)
project(efio_aarch64 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# libopencv-core-dev:arm64 and libopencv-imgproc-dev:arm64 ship no CMake config (that is in
# libopencv-dev, which pulls every module): found by hand.
find_path(EFIO_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_path(EFIO_OPENCV_ARCH_INCLUDE opencv2/cvconfig.h PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/opencv4 REQUIRED NO_DEFAULT_PATH)
find_library(EFIO_OPENCV_CORE opencv_core REQUIRED)
find_library(EFIO_OPENCV_IMGPROC opencv_imgproc REQUIRED)
find_package(Catch2 2.13 REQUIRED)
find_package(benchmark REQUIRED)
include(Catch)

set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_library(efio_core_arm INTERFACE)
target_include_directories(efio_core_arm INTERFACE ${root}/include)
target_include_directories(efio_core_arm SYSTEM INTERFACE ${EFIO_OPENCV_INCLUDE} ${EFIO_OPENCV_ARCH_INCLUDE})
target_link_libraries(efio_core_arm INTERFACE Eigen3::Eigen ${EFIO_OPENCV_IMGPROC} ${EFIO_OPENCV_CORE})
target_compile_options(efio_core_arm INTERFACE -Wall -Wextra -Wpedantic)

add_executable(efio_core_tests
  ${root}/tests/catch_main.cpp
  ${root}/tests/core/test_lie.cpp
  ${root}/tests/core/test_event_buffer.cpp
  ${root}/tests/camera/test_camera.cpp
  ${root}/tests/io/test_parse.cpp
  ${root}/tests/events/test_windows_depth.cpp
  ${root}/tests/imu/test_preintegration.cpp
  ${root}/tests/imu/test_propagation.cpp
  ${root}/tests/imu/test_static_init.cpp)
target_link_libraries(efio_core_tests PRIVATE efio_core_arm Catch2::Catch2)
target_compile_definitions(efio_core_tests PRIVATE EFIO_SOURCE_DIR="${root}")
enable_testing()
catch_discover_tests(efio_core_tests)

add_executable(efio_bench_motion_compensation ${root}/bench/motion_compensation.cpp)
target_link_libraries(efio_bench_motion_compensation PRIVATE efio_core_arm benchmark::benchmark)

# The frontend's stages need OpenCV's video (KLT) and features2d (FAST) too: their arm64
# runtime libraries are enough (the headers are the host's, the same for every arch).
find_library(EFIO_OPENCV_VIDEO NAMES opencv_video libopencv_video.so.406 REQUIRED)
find_library(EFIO_OPENCV_FEATURES2D NAMES opencv_features2d libopencv_features2d.so.406 REQUIRED)
add_executable(efio_bench_frontend_stages ${root}/bench/frontend_stages.cpp)
target_link_libraries(efio_bench_frontend_stages PRIVATE efio_core_arm ${EFIO_OPENCV_VIDEO} ${EFIO_OPENCV_FEATURES2D} benchmark::benchmark)
target_link_options(efio_bench_frontend_stages PRIVATE -Wl,-rpath-link,/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE})
