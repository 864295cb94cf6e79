// libFuzzer: any bytes as one ROS message of each stream, in either byte layout, decoded
// twice by the MessageDecoder the ROS 1 and ROS 2 bag readers share (the second time
// with the event decoder's state of the first). The first byte chooses: bit 0 events as
// EventPacket (else EventArray), bit 1 tolerant, bit 2 CDR (else ROS 1), bits 3-4 the stream.
// Only an efio::Error may come out.
#include <cstdint>

#include "efio/plugins/rosmsg/message_decoder.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t flags = data[0];
  efio::bag::TopicChoice choice;
  choice.topics = {"/events", "/image", "/imu", "/pose"};
  choice.packets = (flags & 1) != 0;
  choice.selected = {"/events", "/image", "/imu", "/pose"};
  const std::string topic = choice.selected[(flags >> 3) & 3];
  efio::bag::MessageDecoder decoder("fuzz", choice, 640, 480, (flags & 2) != 0);
  const auto wire = (flags & 4) ? efio::bag::Wire::cdr : efio::bag::Wire::ros1;
  efio::Batch batch;
  try {
    for (int k = 0; k < 2; ++k) decoder.decode(wire, topic, data + 1, size - 1, batch);
  } catch (const efio::Error&) {
  }
  return 0;
}
