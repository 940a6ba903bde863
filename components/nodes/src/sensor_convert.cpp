#include "sensor_convert.hpp"

#include <cmath>
#include <cstring>

#include "narrate/core/error.hpp"
#include "narrate/perception/scene_estimator.hpp"

namespace narrate::nodes {
namespace {

// Larger images than this are refused before anything is allocated for them.
constexpr std::uint32_t kMaxSide = 8192;

[[noreturn]] void refuse(const std::string& topic, const std::string& field,
                         const std::string& why) {
  throw InputError(topic + ": " + field + ": " + why);
}

// Width, height and step of an image whose pixels are `bytes` wide, and its data length.
void check_layout(const sensor_msgs::msg::Image& m, std::uint32_t bytes, const std::string& topic) {
  if (m.width() == 0 || m.height() == 0 || m.width() > kMaxSide || m.height() > kMaxSide)
    refuse(topic, "width x height",
           std::to_string(m.width()) + "x" + std::to_string(m.height()) + " is not 1.." +
               std::to_string(kMaxSide) + " on each side");
  if (m.step() < bytes * m.width())
    refuse(topic, "step",
           std::to_string(m.step()) + " is less than width * " + std::to_string(bytes) + " = " +
               std::to_string(bytes * m.width()));
  const std::size_t expected = static_cast<std::size_t>(m.step()) * m.height();
  if (m.data().size() != expected)
    refuse(topic, "data",
           std::to_string(m.data().size()) +
               " bytes, but step * height = " + std::to_string(expected));
}

}  // namespace

CameraTopics camera_topics(const std::string& name) {
  const std::string root = "/camera/" + name;
  CameraTopics t;
  t.color = root + "/color/image_raw";
  t.depth = root + "/aligned_depth_to_color/image_raw";
  t.info = root + "/color/camera_info";
  t.calibration = root + "/calibration";
  t.frame = name + "_color_optical_frame";
  return t;
}

sensor_msgs::msg::Image to_msg(const perception::ColorImage& image,
                               const std_msgs::msg::Header& header) {
  sensor_msgs::msg::Image m;
  m.header(header);
  m.height(static_cast<std::uint32_t>(image.height));
  m.width(static_cast<std::uint32_t>(image.width));
  m.encoding(image.encoding);
  m.is_bigendian(0);
  m.step(static_cast<std::uint32_t>(image.step > 0 ? image.step : 3 * image.width));
  m.data(image.data);
  return m;
}

sensor_msgs::msg::Image to_msg(const perception::DepthImageMm& depth,
                               const std_msgs::msg::Header& header) {
  sensor_msgs::msg::Image m;
  m.header(header);
  m.height(static_cast<std::uint32_t>(depth.height));
  m.width(static_cast<std::uint32_t>(depth.width));
  m.encoding("16UC1");
  m.is_bigendian(0);
  m.step(static_cast<std::uint32_t>(2 * depth.width));
  m.data().resize(2 * depth.data.size());
  for (std::size_t i = 0; i < depth.data.size(); ++i) {  // little endian on any host
    m.data()[2 * i] = static_cast<std::uint8_t>(depth.data[i] & 0xff);
    m.data()[2 * i + 1] = static_cast<std::uint8_t>(depth.data[i] >> 8);
  }
  return m;
}

sensor_msgs::msg::CameraInfo to_msg(const perception::CameraInfo& info,
                                    const std_msgs::msg::Header& header) {
  sensor_msgs::msg::CameraInfo m;
  m.header(header);
  m.height(static_cast<std::uint32_t>(info.height));
  m.width(static_cast<std::uint32_t>(info.width));
  m.distortion_model(info.distortion_model);
  m.d(info.d);
  m.k(info.k);
  m.r(info.r);
  m.p(info.p);
  return m;
}

perception::ColorImage color_from_msg(const sensor_msgs::msg::Image& m, const std::string& topic) {
  if (m.encoding() != "rgb8" && m.encoding() != "bgr8")
    refuse(topic, "encoding", "\"" + m.encoding() + "\", expected rgb8 or bgr8");
  check_layout(m, 3, topic);
  perception::ColorImage c;
  c.width = static_cast<int>(m.width());
  c.height = static_cast<int>(m.height());
  c.encoding = m.encoding();
  c.step = static_cast<int>(m.step());
  c.data = m.data();
  return c;
}

perception::DepthImageMm depth_from_msg(const sensor_msgs::msg::Image& m,
                                        const std::string& topic) {
  if (m.encoding() != "16UC1")
    refuse(topic, "encoding", "\"" + m.encoding() + "\", expected 16UC1 (millimetres)");
  if (m.is_bigendian() != 0)
    refuse(topic, "is_bigendian",
           std::to_string(m.is_bigendian()) + ", expected 0 (little endian)");
  check_layout(m, 2, topic);
  perception::DepthImageMm d;
  d.width = static_cast<int>(m.width());
  d.height = static_cast<int>(m.height());
  d.data.resize(static_cast<std::size_t>(m.width()) * m.height());
  for (std::uint32_t v = 0; v < m.height(); ++v) {
    const std::uint8_t* row = m.data().data() + static_cast<std::size_t>(v) * m.step();
    for (std::uint32_t u = 0; u < m.width(); ++u)
      d.data[static_cast<std::size_t>(v) * m.width() + u] =
          static_cast<std::uint16_t>(row[2 * u] | (row[2 * u + 1] << 8));
  }
  return d;
}

perception::CameraInfo info_from_msg(const sensor_msgs::msg::CameraInfo& m,
                                     const std::string& topic) {
  if (m.binning_x() > 1 || m.binning_y() > 1)
    refuse(topic, "binning_x, binning_y",
           std::to_string(m.binning_x()) + ", " + std::to_string(m.binning_y()) +
               ": binned images are not read (their intrinsics are not k's)");
  const auto& roi = m.roi();
  if (roi.x_offset() || roi.y_offset() || (roi.width() && roi.width() != m.width()) ||
      (roi.height() && roi.height() != m.height()))
    refuse(topic, "roi", "a region of interest smaller than the image is not read");
  if (m.d().size() > 14) refuse(topic, "d", std::to_string(m.d().size()) + " coefficients");
  if (m.width() == 0 || m.height() == 0 || m.width() > kMaxSide || m.height() > kMaxSide)
    refuse(topic, "width x height",
           std::to_string(m.width()) + "x" + std::to_string(m.height()) + " is not 1.." +
               std::to_string(kMaxSide) + " on each side");
  perception::CameraInfo c;
  c.width = static_cast<int>(m.width());
  c.height = static_cast<int>(m.height());
  c.distortion_model = m.distortion_model();
  c.d = m.d();
  c.k = m.k();
  c.r = m.r();
  c.p = m.p();
  c.intrinsics(topic);  // NaN or zero intrinsics: named here, with the topic
  return c;
}

perception::CameraFrame frame_from_msgs(const std::string& camera, double stamp,
                                        const sensor_msgs::msg::Image& color,
                                        const sensor_msgs::msg::Image* depth,
                                        const sensor_msgs::msg::CameraInfo& info) {
  const CameraTopics t = camera_topics(camera);
  perception::CameraFrame f;
  f.camera = camera;
  f.stamp = stamp;
  f.info = info_from_msg(info, t.info);
  f.color = color_from_msg(color, t.color);
  if (depth) f.depth = depth_from_msg(*depth, t.depth);
  return f;
}

sensor_msgs::msg::PointCloud2 points_to_msg(
    const std::vector<perception::FrameObservations>& observations,
    const std_msgs::msg::Header& header) {
  // Distinct colours for neighbouring clusters, 0xRRGGBB.
  static constexpr std::uint32_t kColours[] = {0xe6194b, 0x3cb44b, 0xffe119, 0x4363d8,
                                               0xf58231, 0x911eb4, 0x46f0f0, 0xf032e6};
  sensor_msgs::msg::PointCloud2 m;
  m.header(header);
  std::uint32_t offset = 0;
  for (const char* name : {"x", "y", "z", "rgb"}) {
    sensor_msgs::msg::PointField f;
    f.name(name);
    f.offset(offset);
    f.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
    f.count(1);
    m.fields().push_back(f);
    offset += 4;
  }
  m.is_bigendian(false);
  m.point_step(offset);
  std::size_t cluster = 0;
  std::vector<std::uint8_t>& data = m.data();
  for (const auto& o : observations)
    for (const auto& c : o.clusters) {
      const std::uint32_t rgb = kColours[cluster++ % std::size(kColours)];
      for (const auto& p : c.points) {
        const float v[4] = {static_cast<float>(p.x()), static_cast<float>(p.y()),
                            static_cast<float>(p.z()), 0.0f};
        const std::size_t at = data.size();
        data.resize(at + sizeof v);
        std::memcpy(data.data() + at, v, 12);
        std::memcpy(data.data() + at + 12, &rgb, 4);  // little endian host, as CDR carries it
      }
    }
  m.height(1);
  m.width(static_cast<std::uint32_t>(data.size() / offset));
  m.row_step(static_cast<std::uint32_t>(data.size()));
  m.is_dense(true);
  return m;
}

narrate_msgs::msg::MarkerDetections markers_to_msg(
    unsigned long long tick, const std::vector<perception::FrameObservations>& observations,
    const std_msgs::msg::Header& header) {
  narrate_msgs::msg::MarkerDetections m;
  m.header(header);
  m.tick(tick);
  for (const auto& o : observations) {
    for (const auto& det : o.detections) {
      narrate_msgs::msg::MarkerDetection d;
      d.camera(o.camera);
      d.id(det.id);
      for (int i = 0; i < 4; ++i)
        d.corners()[2 * i] = det.corners[i].x(), d.corners()[2 * i + 1] = det.corners[i].y();
      for (const auto& mo : o.markers) {
        if (mo.corners.id != det.id || mo.corners.corners[0] != det.corners[0]) continue;
        d.mapped(true);
        d.object_name(mo.entry.object);
        const Eigen::Vector3d p = mo.pose.camera_from_marker.translation();
        const Eigen::Quaterniond q(mo.pose.camera_from_marker.rotation());
        d.position({p.x(), p.y(), p.z()});
        d.orientation({q.x(), q.y(), q.z(), q.w()});
        d.reprojection_px(mo.pose.reprojection_px);
      }
      m.markers().push_back(d);
    }
  }
  return m;
}

}  // namespace narrate::nodes
