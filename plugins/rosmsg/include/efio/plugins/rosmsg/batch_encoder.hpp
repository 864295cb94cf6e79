#pragma once
// A batch as the messages of the ECD layout, in either byte layout: what both bag writers
// (ROS 1 and ROS 2) write. EventArrays of less than kEventMessageSpan each (recorded at
// their last event's time), Imu, mono8 Image, PoseStamped.
#include <cstddef>

#include <opencv2/core.hpp>

#include "efio/core/source.hpp"
#include "efio/plugins/rosmsg/message_decoder.hpp"
#include "efio/plugins/rosmsg/messages.hpp"

namespace efio::bag {

/// Calls put(topic, type, t, bytes) for every message of `batch`, stream by stream;
/// header(t) makes each message's header.
template <Wire W, class MakeHeader, class Put>
void encodeBatch(const Batch& batch, int width, int height, const Topics& topics, MakeHeader&& header, Put&& put) {
  for (const auto& [begin, end] : eventSlices(batch.events, kEventMessageSpan)) {
    EventArrayMsg m;
    m.header = header(batch.events[end - 1].t);
    m.height = static_cast<std::uint32_t>(height);
    m.width = static_cast<std::uint32_t>(width);
    m.events.assign(batch.events.begin() + static_cast<std::ptrdiff_t>(begin), batch.events.begin() + static_cast<std::ptrdiff_t>(end));
    put(topics.events, kEventArrayType, m.header.stamp, encode<W>(m));
  }
  for (const auto& x : batch.imu) {
    ImuMsg m;
    m.header = header(x.t);
    m.linear_acceleration = x.acc;
    m.angular_velocity = x.gyro;
    put(topics.imu, kImuType, x.t, encode<W>(m));
  }
  for (const auto& f : batch.frames) {
    ImageMsg m;
    m.header = header(f.t);
    m.height = static_cast<std::uint32_t>(f.image.rows);
    m.width = static_cast<std::uint32_t>(f.image.cols);
    m.encoding = "mono8";
    m.step = m.width;
    const cv::Mat c = f.image.isContinuous() ? f.image : f.image.clone();
    m.data.assign(c.data, c.data + c.total());
    put(topics.image, kImageType, f.t, encode<W>(m));
  }
  for (const auto& g : batch.ground_truth) {
    PoseStampedMsg m;
    m.header = header(g.t);
    m.position = g.pose.translation();
    m.orientation = g.pose.quaternion();
    put(topics.pose, kPoseStampedType, g.t, encode<W>(m));
  }
}

}  // namespace efio::bag
