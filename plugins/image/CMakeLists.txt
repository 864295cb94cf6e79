# PNG and JPEG files (libpng, libjpeg): the ECD folders' frames and the programs'
# pictures. Not OpenCV's imgcodecs, which would load GDAL and 78 other libraries into
# every program (0.1 s at each start; docs/performance.md).
efio_add_plugin(image SOURCES src/image_file.cpp DEPENDS PNG::PNG JPEG::JPEG)
