#pragma once
// A message held as its serialised bytes, with its type known at run time, so that
// rosbag_storage can read and write any message without ROS's generated headers (which do
// not compile as C++20).
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <ros/message_traits.h>
#include <ros/serialization.h>

namespace efio::bag::detail {

struct RawMessage {
  std::string datatype, md5, definition;
  std::vector<std::uint8_t> data;
};

}  // namespace efio::bag::detail

namespace ros::message_traits {
template <>
struct MD5Sum<efio::bag::detail::RawMessage> {
  static const char* value(const efio::bag::detail::RawMessage& m) { return m.md5.c_str(); }
  static const char* value() { return "*"; }
};
template <>
struct DataType<efio::bag::detail::RawMessage> {
  static const char* value(const efio::bag::detail::RawMessage& m) { return m.datatype.c_str(); }
  static const char* value() { return "*"; }
};
template <>
struct Definition<efio::bag::detail::RawMessage> {
  static const char* value(const efio::bag::detail::RawMessage& m) { return m.definition.c_str(); }
  static const char* value() { return ""; }
};
}  // namespace ros::message_traits

namespace ros::serialization {
template <>
struct Serializer<efio::bag::detail::RawMessage> {
  template <typename Stream>
  static void write(Stream& s, const efio::bag::detail::RawMessage& m) {
    if (!m.data.empty()) std::memcpy(s.advance(static_cast<std::uint32_t>(m.data.size())), m.data.data(), m.data.size());
  }
  template <typename Stream>
  static void read(Stream& s, efio::bag::detail::RawMessage& m) {
    m.data.resize(s.getLength());
    if (!m.data.empty()) std::memcpy(m.data.data(), s.advance(s.getLength()), m.data.size());
  }
  static std::uint32_t serializedLength(const efio::bag::detail::RawMessage& m) {
    return static_cast<std::uint32_t>(m.data.size());
  }
};
}  // namespace ros::serialization
