add_executable(efio_calib efio_calib.cpp)
target_link_libraries(efio_calib PRIVATE efio::core)
efio_target_warnings(efio_calib)
