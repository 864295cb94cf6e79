find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch2's main() compiled once for every test program.
add_library(efio_catch_main OBJECT catch_main.cpp)
target_link_libraries(efio_catch_main PUBLIC Catch2::Catch2)

# Unit tests: one file per header area, one program, each test case its own ctest entry.
add_executable(efio_unit_tests
  core/test_lie.cpp
  core/test_event_buffer.cpp
  camera/test_camera.cpp
  io/test_parse.cpp
  io/test_evt3.cpp
  io/test_libcaer_cmp.cpp
  io/test_calibration.cpp
  io/test_trajectory.cpp
  core/test_synchronizer.cpp
  core/test_prefetch_source.cpp
  core/test_auto_exposure.cpp
  events/test_windows_depth.cpp
  imu/test_preintegration.cpp
  imu/test_propagation.cpp
  imu/test_static_init.cpp
  backend/test_factors.cpp backend/test_marginalization.cpp
  eval/test_metrics.cpp
  estimator/test_params.cpp estimator/test_sensor_health.cpp estimator/test_dynamic_init.cpp
  test_umbrella.cpp)
target_link_libraries(efio_unit_tests PRIVATE efio::core efio::estimator efio::sim efio_catch_main)
target_compile_definitions(efio_unit_tests PRIVATE EFIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
efio_target_warnings(efio_unit_tests)
catch_discover_tests(efio_unit_tests PROPERTIES LABELS unit)

# Plugin tests: each plugin against fixtures the tests write themselves.
add_executable(efio_plugin_tests plugins/test_ecd.cpp plugins/test_sim.cpp plugins/test_event_frames.cpp
  plugins/test_frontend.cpp plugins/test_sliding_window.cpp plugins/test_aedat.cpp plugins/test_davis.cpp plugins/test_prophesee.cpp
  plugins/test_image.cpp)
target_link_libraries(efio_plugin_tests PRIVATE efio::ecd efio::image efio::sim efio::aedat efio::davis efio::prophesee efio_catch_main
  lz4 zstd JPEG::JPEG)  # JPEG: to write the files the image tests read
target_include_directories(efio_plugin_tests PRIVATE ${EFIO_AEDAT_GENERATED_DIR})  # to write AEDAT 4.0 files
target_compile_definitions(efio_plugin_tests PRIVATE EFIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
efio_target_warnings(efio_plugin_tests)
catch_discover_tests(efio_plugin_tests PROPERTIES LABELS unit)
target_sources(efio_plugin_tests PRIVATE plugins/test_ros_messages.cpp)
target_link_libraries(efio_plugin_tests PRIVATE efio::rosmsg)
if(TARGET efio::rosbag)
  target_sources(efio_plugin_tests PRIVATE plugins/test_rosbag.cpp)
  target_link_libraries(efio_plugin_tests PRIVATE efio::rosbag)
endif()
if(TARGET efio::rosbag2)
  target_sources(efio_plugin_tests PRIVATE plugins/test_rosbag2.cpp)
  find_package(SQLite3 REQUIRED)  # the tests corrupt a bag with it
  target_link_libraries(efio_plugin_tests PRIVATE efio::rosbag2 SQLite::SQLite3)
endif()

if(TARGET efio::hdf5)
  target_sources(efio_plugin_tests PRIVATE plugins/test_hdf5.cpp)  # writes its fixtures with libhdf5 itself
  target_include_directories(efio_plugin_tests SYSTEM PRIVATE ${EFIO_HDF5_INCLUDE_DIRS})
  target_link_libraries(efio_plugin_tests PRIVATE efio::hdf5 ${EFIO_HDF5_LIBRARIES})
endif()

# The command-line programs, run as a user runs them.
if(EFIO_BUILD_EXAMPLES)
  target_sources(efio_plugin_tests PRIVATE plugins/test_programs.cpp)
  target_compile_definitions(efio_plugin_tests PRIVATE EFIO_INSPECT_BIN="$<TARGET_FILE:efio_inspect>"
                                                       EFIO_RENDER_BIN="$<TARGET_FILE:efio_render>"
                                                       EFIO_RECORD_BIN="$<TARGET_FILE:efio_record>")
  add_dependencies(efio_plugin_tests efio_inspect efio_render efio_record)
endif()

# End to end: the estimators on simulated sequences, and efio_run (Release for meaningful numbers).
add_executable(efio_e2e_tests end_to_end/test_estimator.cpp end_to_end/test_faults.cpp end_to_end/test_hard_conditions.cpp
  end_to_end/test_start_in_motion.cpp)
target_link_libraries(efio_e2e_tests PRIVATE efio::estimator efio::sim efio::ecd efio_catch_main)
target_compile_definitions(efio_e2e_tests PRIVATE EFIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
efio_target_warnings(efio_e2e_tests)
catch_discover_tests(efio_e2e_tests PROPERTIES LABELS e2e)
if(EFIO_BUILD_EXAMPLES)
  target_sources(efio_e2e_tests PRIVATE end_to_end/test_efio_run.cpp)
  if(TARGET efio::rosbag2)
    target_link_libraries(efio_e2e_tests PRIVATE efio::rosbag2)
    target_compile_definitions(efio_e2e_tests PRIVATE EFIO_HAVE_ROSBAG2)
  endif()
  if(TARGET efio::hdf5)
    target_link_libraries(efio_e2e_tests PRIVATE efio::hdf5)
    target_compile_definitions(efio_e2e_tests PRIVATE EFIO_HAVE_HDF5)
  endif()
  target_compile_definitions(efio_e2e_tests PRIVATE EFIO_RUN_BIN="$<TARGET_FILE:efio_run>" EFIO_EVAL_BIN="$<TARGET_FILE:efio_eval>")
  add_dependencies(efio_e2e_tests efio_run efio_eval)
endif()

# The installed package works for an outside project (tests/consumer).
add_test(NAME consumer_project_builds_against_install
  COMMAND ${CMAKE_COMMAND}
    -DEFIO_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-check
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check_install.cmake)
set_tests_properties(consumer_project_builds_against_install PROPERTIES LABELS install)
