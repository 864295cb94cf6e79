# ROS1 bags through Debian's rosbag_storage. Built only when the library is found; the
# README's set-up installs it (librosbag-storage-dev).
find_package(rosbag_storage QUIET)
find_package(rostime QUIET)
find_package(roscpp_serialization QUIET)
if(NOT rosbag_storage_FOUND OR NOT rostime_FOUND OR NOT roscpp_serialization_FOUND)
  message(STATUS "efio: rosbag_storage not found; the rosbag plugin is not built")
  return()
endif()

efio_add_plugin(rosbag SOURCES src/rosbag_source.cpp src/rosbag_writer.cpp DEPENDS efio::rosmsg)
target_include_directories(efio_rosbag_plugin SYSTEM PRIVATE ${rosbag_storage_INCLUDE_DIRS})
target_link_libraries(efio_rosbag_plugin PRIVATE ${rosbag_storage_LIBRARIES} ${rostime_LIBRARIES}
                                          ${roscpp_serialization_LIBRARIES})
