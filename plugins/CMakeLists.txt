# Each plugin is its own target, efio::<name>, linked by the programs that need it.
# efio_add_plugin registers it for export on install.
function(efio_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS" ${ARGN})
  add_library(efio_${name} STATIC ${ARG_SOURCES})
  add_library(efio::${name} ALIAS efio_${name})
  set_target_properties(efio_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(efio_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(efio_${name} PUBLIC efio::core ${ARG_DEPENDS})
  efio_target_warnings(efio_${name})
  install(DIRECTORY include/efio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set_property(GLOBAL APPEND PROPERTY EFIO_PLUGINS efio_${name})
endfunction()

add_subdirectory(ecd)
add_subdirectory(rosbag)
