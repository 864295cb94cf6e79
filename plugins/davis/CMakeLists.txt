# The DAVIS camera: the protocol, the byte-stream decoder, raw captures, auto-exposure, and
# the live source over libusb-1.0 (Debian's libusb-1.0-0-dev; no libcaer, no ROS).
find_path(EFIO_LIBUSB_INCLUDE libusb-1.0/libusb.h REQUIRED)
find_library(EFIO_LIBUSB usb-1.0 REQUIRED)
efio_add_plugin(davis SOURCES src/protocol.cpp src/decoder.cpp src/raw_capture_source.cpp
                src/davis_source.cpp)
target_link_libraries(efio_davis_plugin PRIVATE usb-1.0)
install(FILES udev/65-efio-davis.rules DESTINATION ${CMAKE_INSTALL_DATADIR}/efio/udev)
