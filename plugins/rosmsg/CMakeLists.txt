# The ROS message layer shared by the ROS 1 and ROS 2 bag readers (topic choice, the
# messages in ROS 1 and CDR byte layouts, their decoding into batches). No ROS needed.
efio_add_plugin(rosmsg SOURCES src/message_decoder.cpp)
