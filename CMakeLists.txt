cmake_minimum_required(VERSION 3.21)
project(efio VERSION 0.1.0 DESCRIPTION "Events, Frames, IMU Odometry" LANGUAGES CXX)

# Tests, benchmarks and examples only when efio is the project being built, not when it
# is pulled in with add_subdirectory / FetchContent.
option(EFIO_BUILD_TESTS "Build the unit and end-to-end tests" ${PROJECT_IS_TOP_LEVEL})
option(EFIO_BUILD_EXAMPLES "Build the command-line programs" ${PROJECT_IS_TOP_LEVEL})
option(EFIO_BUILD_BENCHMARKS "Build the Google Benchmark harnesses" ${PROJECT_IS_TOP_LEVEL})
option(EFIO_BUILD_FUZZERS "Build the libFuzzer targets (clang; the fuzz preset)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(EfioDependencies)
include(EfioWarnings)

# ---- efio::core: the header-only estimation core ---------------------------------------
add_library(efio_core INTERFACE)
add_library(efio::core ALIAS efio_core)
set_target_properties(efio_core PROPERTIES EXPORT_NAME core)
target_include_directories(efio_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(efio_core INTERFACE cxx_std_20)
target_link_libraries(efio_core INTERFACE ${EFIO_CORE_DEPENDENCIES})

# ---- efio::estimator: the shipped estimator configurations, compiled once ------------
add_library(efio_estimator STATIC src/estimator/estimator.cpp)
add_library(efio::estimator ALIAS efio_estimator)
set_target_properties(efio_estimator PROPERTIES EXPORT_NAME estimator POSITION_INDEPENDENT_CODE ON)
target_link_libraries(efio_estimator PUBLIC efio::core)
efio_target_warnings(efio_estimator)

# ---- plugins: sources of measurements, each its own target ----------------------------
add_subdirectory(plugins)

if(EFIO_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(EFIO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(EFIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EFIO_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

include(EfioInstall)
