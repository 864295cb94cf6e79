# Event Camera Dataset text folders: reader (a Source) and writer.
efio_add_plugin(ecd SOURCES src/ecd_source.cpp src/ecd_writer.cpp DEPENDS efio::image)
