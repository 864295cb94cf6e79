#pragma once
// The messages event-camera bags carry, decoded and encoded by hand in both byte layouts
// (ROS's generated headers do not compile as C++20, and ROS 2's need a ROS install):
//   Wire::ros1  ROS 1: little-endian fields packed without padding, a u32 length before
//               strings and variable arrays, none before fixed arrays; Header has a seq.
//   Wire::cdr   ROS 2: a 4-byte encapsulation header (00 01 00 00: CDR, little-endian),
//               then each field aligned to its own size (8 at most) from the end of that
//               header; strings carry their terminating NUL in their u32 length; Header
//               has no seq, and its time is int32 sec + uint32 nanosec.
// Decoding never reads past the buffer: a short or inconsistent message is a DecodeError.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efio/core/error.hpp"
#include "efio/core/event.hpp"
#include "efio/core/time.hpp"

namespace efio::bag {

enum class Wire { ros1, cdr };

/// Message type names and MD5 sums as ROS 1 defines them. ROS 2 names the same types
/// with "/msg/" after the package (ros2Name).
struct RosType {
  const char* name;
  const char* md5;
  const char* definition;
};
inline constexpr RosType kEventArrayType{"dvs_msgs/EventArray", "5e8beee5a6c107e504c2e78903c224b8",
                                         "Header header\nuint32 height\nuint32 width\nEvent[] events\n"};
/// The packed events of the current ROS event-camera drivers (Prophesee/Metavision,
/// iniVation through libcaer): `events` holds them in the wire format `encoding` names.
inline constexpr RosType kEventPacketType{"event_camera_msgs/EventPacket", "8a6101b351a64529ac77bd8b71074e52",
                                          "Header header\nuint32 height\nuint32 width\nuint64 seq\nuint64 time_base\n"
                                          "string encoding\nbool is_bigendian\nuint8[] events\n"};
inline constexpr RosType kImageType{"sensor_msgs/Image", "060021388200f6f0f447d0fcd9c64743",
                                    "Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
                                    "uint32 step\nuint8[] data\n"};
inline constexpr RosType kImuType{"sensor_msgs/Imu", "6a62c6daae103f4ff57a132d6f95cec2",
                                  "Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
                                  "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
                                  "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n"};
inline constexpr RosType kPoseStampedType{"geometry_msgs/PoseStamped", "d3812c3cbc69362b77dc0b19b345f8f5",
                                          "Header header\ngeometry_msgs/Pose pose\n"};

/// "dvs_msgs/EventArray" -> "dvs_msgs/msg/EventArray".
inline std::string ros2Name(const RosType& type) {
  const std::string name = type.name;
  const auto slash = name.find('/');
  return name.substr(0, slash) + "/msg" + name.substr(slash);
}

/// A message shorter than its fields say, or otherwise inconsistent.
class DecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Header {
  std::uint32_t seq = 0;  ///< ROS 1 only
  Timestamp stamp = 0;
  std::string frame_id;
};

struct EventArrayMsg {
  Header header;
  std::uint32_t height = 0, width = 0;
  EventArray events;
};

struct EventPacketMsg {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::uint64_t seq = 0;
  std::uint64_t time_base = 0;  ///< ns of sensor time, for the encodings that use it
  std::string encoding;
  std::uint8_t is_bigendian = 0;
  std::vector<std::uint8_t> events;
};

struct ImageMsg {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string encoding;
  std::uint8_t is_bigendian = 0;
  std::uint32_t step = 0;
  std::vector<std::uint8_t> data;
};

struct ImuMsg {
  Header header;
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();
};

struct PoseStampedMsg {
  Header header;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

/// Reads fields from a byte buffer, checking every length.
template <Wire W>
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : p_(data), origin_(data), end_(data + size) {
    if constexpr (W == Wire::cdr) {
      need(4);
      if (p_[0] == 0 && p_[1] == 0) throw DecodeError("big-endian CDR is not supported");
      if (p_[0] != 0 || p_[1] != 1)
        throw DecodeError("not a CDR message (encapsulation " + std::to_string(p_[0]) + " " + std::to_string(p_[1]) +
                          ", expected 0 1)");
      p_ += 4;
      origin_ = p_;
    }
  }

  template <class T>
  T pod() {
    align(sizeof(T));
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  Timestamp time() {
    std::int64_t sec = 0;
    if constexpr (W == Wire::cdr) {
      sec = pod<std::int32_t>();
      if (sec < 0) throw DecodeError("negative time");
    } else {
      sec = pod<std::uint32_t>();
    }
    const auto nsec = pod<std::uint32_t>();
    if (nsec >= 1'000'000'000u) throw DecodeError("time with nanoseconds >= 1e9");
    return sec * kNanosecondsPerSecond + nsec;
  }
  std::string string() {
    const auto n = pod<std::uint32_t>();
    need(n);
    std::size_t length = n;
    if constexpr (W == Wire::cdr) {  // the length counts the NUL
      if (n == 0 || p_[n - 1] != 0) throw DecodeError("CDR string without its terminating NUL");
      length = n - 1;
    }
    std::string s(reinterpret_cast<const char*>(p_), length);
    p_ += n;
    return s;
  }
  Header header() {
    Header h;
    if constexpr (W == Wire::ros1) h.seq = pod<std::uint32_t>();
    h.stamp = time();
    h.frame_id = string();
    return h;
  }
  Eigen::Vector3d vector3() {
    const double x = pod<double>(), y = pod<double>(), z = pod<double>();
    return {x, y, z};
  }
  /// Skips a fixed array of n doubles (covariances).
  void skipDoubles(std::size_t n) {
    align(8);
    need(8 * n);
    p_ += 8 * n;
  }
  /// The bytes of a uint8[] field.
  std::vector<std::uint8_t> bytes() {
    const auto n = pod<std::uint32_t>();
    need(n);
    std::vector<std::uint8_t> out(p_, p_ + n);
    p_ += n;
    return out;
  }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  void align(std::size_t n) {
    if constexpr (W == Wire::cdr) {
      const std::size_t a = std::min<std::size_t>(n, 8);
      const std::size_t pad = (a - static_cast<std::size_t>(p_ - origin_) % a) % a;
      need(pad);
      p_ += pad;
    }
  }
  void need(std::size_t n) const {
    if (remaining() < n) throw DecodeError("message truncated");
  }
  const std::uint8_t* p_;
  const std::uint8_t* origin_;
  const std::uint8_t* end_;
};

/// Appends fields to a byte buffer.
template <Wire W>
class Writer {
 public:
  Writer() {
    if constexpr (W == Wire::cdr) out = {0, 1, 0, 0};
  }
  template <class T>
  void pod(T v) {
    align(sizeof(T));
    const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), b, b + sizeof(T));
  }
  void time(Timestamp t) {
    if constexpr (W == Wire::cdr)
      pod(static_cast<std::int32_t>(t / kNanosecondsPerSecond));
    else
      pod(static_cast<std::uint32_t>(t / kNanosecondsPerSecond));
    pod(static_cast<std::uint32_t>(t % kNanosecondsPerSecond));
  }
  void string(const std::string& s) {
    const bool nul = W == Wire::cdr;
    pod(static_cast<std::uint32_t>(s.size() + (nul ? 1 : 0)));
    out.insert(out.end(), s.begin(), s.end());
    if (nul) out.push_back(0);
  }
  void header(const Header& h) {
    if constexpr (W == Wire::ros1) pod(h.seq);
    time(h.stamp);
    string(h.frame_id);
  }
  void vector3(const Eigen::Vector3d& v) {
    pod(v.x());
    pod(v.y());
    pod(v.z());
  }
  void bytes(const std::vector<std::uint8_t>& b) {
    pod(static_cast<std::uint32_t>(b.size()));
    out.insert(out.end(), b.begin(), b.end());
  }
  std::vector<std::uint8_t> out;

 private:
  void align(std::size_t n) {
    if constexpr (W == Wire::cdr) {
      const std::size_t a = std::min<std::size_t>(n, 8);
      while ((out.size() - 4) % a != 0) out.push_back(0);
    }
  }
};

/// The time an event message of our writers spans at most.
inline constexpr Duration kEventMessageSpan = milliseconds(10);

/// Where a writer cuts a batch's events into messages: [begin, end) ranges spanning less
/// than `span` each, so that each message is recorded soon after its events, as a driver
/// publishes them (a reader orders by recording time).
inline std::vector<std::pair<std::size_t, std::size_t>> eventSlices(const EventArray& events, Duration span) {
  std::vector<std::pair<std::size_t, std::size_t>> slices;
  for (std::size_t begin = 0; begin < events.size();) {
    std::size_t end = begin + 1;
    while (end < events.size() && events[end].t - events[begin].t < span) ++end;
    slices.emplace_back(begin, end);
    begin = end;
  }
  return slices;
}

template <Wire W = Wire::ros1>
EventArrayMsg decodeEventArray(const std::uint8_t* data, std::size_t size) {
  Reader<W> r(data, size);
  EventArrayMsg m;
  m.header = r.header();
  m.height = r.template pod<std::uint32_t>();
  m.width = r.template pod<std::uint32_t>();
  const auto n = r.template pod<std::uint32_t>();
  if (static_cast<std::uint64_t>(n) * 13u > r.remaining()) throw DecodeError("message truncated (event array)");
  m.events.resize(n);
  for (auto& e : m.events) {
    e.x = r.template pod<std::uint16_t>();
    e.y = r.template pod<std::uint16_t>();
    e.t = r.time();
    e.polarity = r.template pod<std::uint8_t>() != 0;
  }
  return m;
}

template <Wire W = Wire::ros1>
std::vector<std::uint8_t> encode(const EventArrayMsg& m) {
  Writer<W> w;
  w.header(m.header);
  w.pod(m.height);
  w.pod(m.width);
  w.pod(static_cast<std::uint32_t>(m.events.size()));
  for (const auto& e : m.events) {
    w.pod(e.x);
    w.pod(e.y);
    w.time(e.t);
    w.pod(static_cast<std::uint8_t>(e.polarity));
  }
  return std::move(w.out);
}

template <Wire W = Wire::ros1>
EventPacketMsg decodeEventPacket(const std::uint8_t* data, std::size_t size) {
  Reader<W> r(data, size);
  EventPacketMsg m;
  m.header = r.header();
  m.height = r.template pod<std::uint32_t>();
  m.width = r.template pod<std::uint32_t>();
  m.seq = r.template pod<std::uint64_t>();
  m.time_base = r.template pod<std::uint64_t>();
  m.encoding = r.string();
  m.is_bigendian = r.template pod<std::uint8_t>();
  m.events = r.bytes();
  return m;
}

template <Wire W = Wire::ros1>
std::vector<std::uint8_t> encode(const EventPacketMsg& m) {
  Writer<W> w;
  w.header(m.header);
  w.pod(m.height);
  w.pod(m.width);
  w.pod(m.seq);
  w.pod(m.time_base);
  w.string(m.encoding);
  w.pod(m.is_bigendian);
  w.bytes(m.events);
  return std::move(w.out);
}

template <Wire W = Wire::ros1>
ImageMsg decodeImage(const std::uint8_t* data, std::size_t size) {
  Reader<W> r(data, size);
  ImageMsg m;
  m.header = r.header();
  m.height = r.template pod<std::uint32_t>();
  m.width = r.template pod<std::uint32_t>();
  m.encoding = r.string();
  m.is_bigendian = r.template pod<std::uint8_t>();
  m.step = r.template pod<std::uint32_t>();
  m.data = r.bytes();
  if (static_cast<std::uint64_t>(m.step) * m.height > m.data.size())
    throw DecodeError("image data shorter than step x height");
  return m;
}

template <Wire W = Wire::ros1>
std::vector<std::uint8_t> encode(const ImageMsg& m) {
  Writer<W> w;
  w.header(m.header);
  w.pod(m.height);
  w.pod(m.width);
  w.string(m.encoding);
  w.pod(m.is_bigendian);
  w.pod(m.step);
  w.bytes(m.data);
  return std::move(w.out);
}

template <Wire W = Wire::ros1>
ImuMsg decodeImu(const std::uint8_t* data, std::size_t size) {
  Reader<W> r(data, size);
  ImuMsg m;
  m.header = r.header();
  r.skipDoubles(4 + 9);  // orientation, its covariance
  m.angular_velocity = r.vector3();
  r.skipDoubles(9);
  m.linear_acceleration = r.vector3();
  r.skipDoubles(9);
  return m;
}

template <Wire W = Wire::ros1>
std::vector<std::uint8_t> encode(const ImuMsg& m) {
  Writer<W> w;
  w.header(m.header);
  for (double v : {0.0, 0.0, 0.0, 1.0}) w.pod(v);
  for (int i = 0; i < 9; ++i) w.pod(i == 0 ? -1.0 : 0.0);  // orientation unknown (REP 145)
  w.vector3(m.angular_velocity);
  for (int i = 0; i < 9; ++i) w.pod(0.0);
  w.vector3(m.linear_acceleration);
  for (int i = 0; i < 9; ++i) w.pod(0.0);
  return std::move(w.out);
}

template <Wire W = Wire::ros1>
PoseStampedMsg decodePoseStamped(const std::uint8_t* data, std::size_t size) {
  Reader<W> r(data, size);
  PoseStampedMsg m;
  m.header = r.header();
  m.position = r.vector3();
  const double x = r.template pod<double>(), y = r.template pod<double>(), z = r.template pod<double>(),
               w = r.template pod<double>();
  m.orientation = Eigen::Quaterniond(w, x, y, z);
  return m;
}

template <Wire W = Wire::ros1>
std::vector<std::uint8_t> encode(const PoseStampedMsg& m) {
  Writer<W> w;
  w.header(m.header);
  w.vector3(m.position);
  for (double v : {m.orientation.x(), m.orientation.y(), m.orientation.z(), m.orientation.w()}) w.pod(v);
  return std::move(w.out);
}

}  // namespace efio::bag
