add_executable(efio_calib efio_calib.cpp)
target_link_libraries(efio_calib PRIVATE efio::core)
efio_target_warnings(efio_calib)

# Dataset programs open ECD folders and, when built, ROS bags.
add_library(efio_datasets INTERFACE)
target_link_libraries(efio_datasets INTERFACE efio::ecd)
if(TARGET efio::rosbag)
  target_link_libraries(efio_datasets INTERFACE efio::rosbag)
  target_compile_definitions(efio_datasets INTERFACE EFIO_HAVE_ROSBAG)
endif()

add_executable(efio_inspect efio_inspect.cpp)
target_link_libraries(efio_inspect PRIVATE efio_datasets)
efio_target_warnings(efio_inspect)

add_executable(efio_sim efio_sim.cpp)
target_link_libraries(efio_sim PRIVATE efio::sim efio::ecd)
efio_target_warnings(efio_sim)

add_executable(efio_render efio_render.cpp)
target_link_libraries(efio_render PRIVATE efio::ecd)
efio_target_warnings(efio_render)

add_executable(efio_run efio_run.cpp)
target_link_libraries(efio_run PRIVATE efio::estimator efio::sim efio_datasets)
efio_target_warnings(efio_run)

# A user-composed variant (docs/writing-a-policy.md): compiled in CI.
add_executable(efio_custom_estimator custom_estimator.cpp)
target_link_libraries(efio_custom_estimator PRIVATE efio::core efio::sim)
efio_target_warnings(efio_custom_estimator)

add_executable(efio_eval efio_eval.cpp)
target_link_libraries(efio_eval PRIVATE efio::core)
efio_target_warnings(efio_eval)
