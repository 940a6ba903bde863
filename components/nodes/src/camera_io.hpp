#pragma once
// The typed readers and writers of the camera and perception topics.

#include <narrate_msgs/PerceptionPubSubTypes.h>
#include <narrate_msgs/SensorPubSubTypes.h>

#include <cmath>
#include <functional>

#include "sensor_convert.hpp"
#include "setup.hpp"

namespace narrate::nodes {

using ImageWriter = dds::Writer<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>;
using ImageReader = dds::Reader<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>;
using InfoWriter =
    dds::Writer<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>;
using InfoReader =
    dds::Reader<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>;
using CloudWriter =
    dds::Writer<sensor_msgs::msg::PointCloud2, sensor_msgs::msg::PointCloud2PubSubType>;
using MarkersWriter =
    dds::Writer<narrate_msgs::msg::MarkerDetections, narrate_msgs::msg::MarkerDetectionsPubSubType>;

/// The tick of a camera sample: its stamp (sim time) in physics ticks of `tick_s`.
template <class T>
unsigned long long tick_of_stamp(const T& m, double tick_s) {
  return static_cast<unsigned long long>(std::llround(from_time(m.header().stamp()) / tick_s));
}

/// For Reader::wait_for on a camera topic: the sample of physics tick k, and the older ones.
template <class T>
std::function<bool(const T&)> stamped_at(unsigned long long k, double tick_s) {
  return [k, tick_s](const T& m) { return tick_of_stamp(m, tick_s) == k; };
}
template <class T>
std::function<bool(const T&)> stamped_before(unsigned long long k, double tick_s) {
  return [k, tick_s](const T& m) { return tick_of_stamp(m, tick_s) < k; };
}
template <class T>
std::function<bool(const T&)> stamped_after(unsigned long long k, double tick_s) {
  return [k, tick_s](const T& m) { return tick_of_stamp(m, tick_s) > k; };
}

/// A camera sample of physics tick k (colour, depth or info) from `reader`. nullopt: `go` said
/// stop, or (`overtaken` set) a later tick's sample came first: a camera that does not wait for
/// its reader (a robot on its own clock) and a history of two frames mean tick k's is gone, and
/// waiting for it would wait for ever. Throws PeerLost as Reader::wait_for does.
template <class Msg, class R>
std::optional<Msg> camera_sample(R& reader, unsigned long long k, double tick_s,
                                 const std::string& who, double timeout_s,
                                 const std::function<bool()>& go, bool& overtaken) {
  return reader.wait_for(stamped_at<Msg>(k, tick_s), stamped_before<Msg>(k, tick_s), who, timeout_s,
                         [&] {
                           overtaken = reader.has(stamped_after<Msg>(k, tick_s));
                           return !overtaken && go();
                         });
}

}  // namespace narrate::nodes
