# Each plugin is its own target, efio::<name>, linked by the programs that need it.
# efio_add_plugin registers it for export on install.
function(efio_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS" ${ARGN})
  set(target efio_${name}_plugin)  # programs own the plain names (efio_sim, ...)
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(efio::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC efio::core ${ARG_DEPENDS})
  efio_target_warnings(${target})
  install(DIRECTORY include/efio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set_property(GLOBAL APPEND PROPERTY EFIO_PLUGINS ${target})
endfunction()

add_subdirectory(image)
add_subdirectory(ecd)
add_subdirectory(sim)
add_subdirectory(rosmsg)
add_subdirectory(rosbag)
add_subdirectory(rosbag2)
add_subdirectory(hdf5)
add_subdirectory(aedat)
add_subdirectory(davis)
add_subdirectory(prophesee)
