# iniVation AEDAT 2.0 / 3.1 / 4.0 files. AEDAT 4.0 packets are FlatBuffers (our own schemas
# in schemas/, compiled by Debian's flatc; reading needs only the header-only runtime),
# compressed with LZ4 or Zstd.
find_package(FlatBuffers REQUIRED CONFIG)
find_program(EFIO_FLATC flatc REQUIRED)

set(schemas io_header events frame imu trigger)
set(generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/efio/aedat/fb)
set(generated)
foreach(schema IN LISTS schemas)
  set(header ${generated_dir}/${schema}_generated.h)
  add_custom_command(OUTPUT ${header}
    COMMAND ${EFIO_FLATC} --cpp --scoped-enums -o ${generated_dir} ${CMAKE_CURRENT_SOURCE_DIR}/schemas/${schema}.fbs
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/schemas/${schema}.fbs
    COMMENT "flatc ${schema}.fbs" VERBATIM)
  list(APPEND generated ${header})
endforeach()
add_custom_target(efio_aedat_schemas DEPENDS ${generated})

efio_add_plugin(aedat SOURCES src/aedat_source.cpp src/aedat2.cpp src/aedat3.cpp src/aedat4.cpp)
add_dependencies(efio_aedat_plugin efio_aedat_schemas)
# The generated headers are the plugin's own (and its tests'); not installed.
target_include_directories(efio_aedat_plugin PRIVATE $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)
set(EFIO_AEDAT_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated CACHE INTERNAL "")
target_link_libraries(efio_aedat_plugin PRIVATE lz4 zstd)
