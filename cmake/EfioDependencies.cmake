# Dependencies of the header-only core. Kept in one list so the installed package
# config (efioConfig.cmake.in) finds exactly the same ones.
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
set(EFIO_OPENCV_COMPONENTS core imgproc video features2d)  # image files: plugins/image
find_package(OpenCV 4 REQUIRED COMPONENTS ${EFIO_OPENCV_COMPONENTS})
find_package(Ceres 2.1 REQUIRED)
find_package(PNG REQUIRED)   # efio::image (plugins/image)
find_package(JPEG REQUIRED)

set(EFIO_CORE_DEPENDENCIES Eigen3::Eigen yaml-cpp Ceres::ceres)
foreach(component IN LISTS EFIO_OPENCV_COMPONENTS)
  list(APPEND EFIO_CORE_DEPENDENCIES opencv_${component})
endforeach()
