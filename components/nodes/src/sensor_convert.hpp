#pragma once
// Camera frames <-> ROS 2's sensor_msgs (Image rgb8 and 16UC1, CameraInfo), the perception
// participant's clusters as a PointCloud2 and its markers as MarkerDetections. A sample from the
// wire is checked for what perception::validate_frame cannot see (step against width, data
// length, byte order, binning) and refused with an InputError naming the topic and the field.

#include <narrate_msgs/Perception.h>
#include <narrate_msgs/Sensor.h>

#include <string>
#include <vector>

#include "narrate/perception/camera_frame.hpp"
#include "ros_time.hpp"

namespace narrate::perception {
struct FrameObservations;
}

namespace narrate::nodes {

/// The three topics of camera `name`, named as the RealSense ROS wrapper names them.
struct CameraTopics {
  std::string color;        ///< /camera/NAME/color/image_raw
  std::string depth;        ///< /camera/NAME/aligned_depth_to_color/image_raw
  std::string info;         ///< /camera/NAME/color/camera_info
  std::string calibration;  ///< /camera/NAME/calibration: its pose in the world, latched
  std::string frame;        ///< the optical frame id, NAME_color_optical_frame
};
CameraTopics camera_topics(const std::string& name);

sensor_msgs::msg::Image to_msg(const perception::ColorImage& image,
                               const std_msgs::msg::Header& header);
/// 16UC1, little endian, step = 2 * width.
sensor_msgs::msg::Image to_msg(const perception::DepthImageMm& depth,
                               const std_msgs::msg::Header& header);
sensor_msgs::msg::CameraInfo to_msg(const perception::CameraInfo& info,
                                    const std_msgs::msg::Header& header);

/// Throws InputError naming `topic` and the field for a sample that does not hold what it says.
perception::ColorImage color_from_msg(const sensor_msgs::msg::Image& m, const std::string& topic);
perception::DepthImageMm depth_from_msg(const sensor_msgs::msg::Image& m, const std::string& topic);
perception::CameraInfo info_from_msg(const sensor_msgs::msg::CameraInfo& m,
                                     const std::string& topic);

/// The frame of camera `camera` from its samples (`depth` null: a colour-only camera), stamped
/// `stamp` (the tick's sim time, exact). Throws InputError as above; the frame is then checked
/// by perception::validate_frame where it is observed.
perception::CameraFrame frame_from_msgs(const std::string& camera, double stamp,
                                        const sensor_msgs::msg::Image& color,
                                        const sensor_msgs::msg::Image* depth,
                                        const sensor_msgs::msg::CameraInfo& info);

/// The clustered points of every camera's observations, world frame, as PointCloud2 fields x, y,
/// z (float32) and rgb (packed in a float32 as PCL and ROS do: 0x00RRGGBB), each cluster in its
/// own colour; one row, dense.
sensor_msgs::msg::PointCloud2 points_to_msg(
    const std::vector<perception::FrameObservations>& observations,
    const std_msgs::msg::Header& header);

/// Every marker the cameras found (mapped ones with their pose in the camera's optical frame).
narrate_msgs::msg::MarkerDetections markers_to_msg(
    unsigned long long tick, const std::vector<perception::FrameObservations>& observations,
    const std_msgs::msg::Header& header);

}  // namespace narrate::nodes
