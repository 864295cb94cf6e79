# `cmake --install` exports efio::core and every built plugin, so that an outside project
# can do find_package(efio CONFIG REQUIRED).
include(CMakePackageConfigHelpers)

install(DIRECTORY include/efio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
get_property(efio_plugins GLOBAL PROPERTY EFIO_PLUGINS)
install(TARGETS efio_core efio_estimator ${efio_plugins} EXPORT efioTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(EFIO_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/efio)
install(EXPORT efioTargets NAMESPACE efio:: DESTINATION ${EFIO_CMAKE_DIR})

configure_package_config_file(cmake/efioConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/efioConfig.cmake INSTALL_DESTINATION ${EFIO_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/efioConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/efioConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/efioConfigVersion.cmake
        DESTINATION ${EFIO_CMAKE_DIR})
