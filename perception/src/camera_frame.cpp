// Camera info and frame checks: every field a camera sends is validated before perception reads
// it, and a bad one is named.

#include "narrate/perception/camera_frame.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "narrate/core/error.hpp"

namespace narrate::perception {
namespace {

using nlohmann::json;

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void check_entry(const std::string& where, const char* field, int index, const char* meaning,
                 double value, bool positive) {
  const bool ok = std::isfinite(value) && (!positive || value > 0.0);
  if (ok) return;
  throw InputError(where + "." + field + "[" + std::to_string(index) + "]" +
                   (meaning ? std::string(" (") + meaning + ")" : std::string()) +
                   (positive ? ": must be finite and > 0, found " : ": must be finite, found ") +
                   number_text(value));
}

}  // namespace

CameraInfo CameraInfo::from(const PinholeIntrinsics& k) {
  CameraInfo info;
  info.width = k.width;
  info.height = k.height;
  info.d.assign(5, 0.0);
  info.k = {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0};
  info.p = {k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return info;
}

PinholeIntrinsics CameraInfo::intrinsics(const std::string& where) const {
  if (width <= 0 || width > 16384)
    throw InputError(where + ".width: must be within 1..16384, found " + std::to_string(width));
  if (height <= 0 || height > 16384)
    throw InputError(where + ".height: must be within 1..16384, found " + std::to_string(height));
  check_entry(where, "k", 0, "fx", k[0], true);
  check_entry(where, "k", 4, "fy", k[4], true);
  check_entry(where, "k", 2, "cx", k[2], false);
  check_entry(where, "k", 5, "cy", k[5], false);
  for (int i : {1, 3, 6, 7, 8}) check_entry(where, "k", i, nullptr, k[i], false);
  for (std::size_t i = 0; i < r.size(); ++i)
    check_entry(where, "r", static_cast<int>(i), nullptr, r[i], false);
  for (std::size_t i = 0; i < p.size(); ++i)
    check_entry(where, "p", static_cast<int>(i), nullptr, p[i], false);
  for (std::size_t i = 0; i < d.size(); ++i) {
    check_entry(where, "d", static_cast<int>(i), nullptr, d[i], false);
    // Perception models an undistorted (rectified) pinhole camera, as RealSense colour streams
    // and the simulator are.
    if (std::abs(d[i]) > 1e-9)
      throw InputError(where + ".d[" + std::to_string(i) +
                       "]: distortion is not supported (rectified images only), found " +
                       number_text(d[i]));
  }
  if (!distortion_model.empty() && distortion_model != "plumb_bob" &&
      distortion_model != "rational_polynomial" && distortion_model != "equidistant")
    throw InputError(where + ".distortion_model: unknown model \"" + distortion_model +
                     "\" (plumb_bob, rational_polynomial, equidistant)");
  if (k[1] != 0.0) throw InputError(where + ".k[1] (skew): must be 0, found " + number_text(k[1]));
  PinholeIntrinsics out;
  out.width = width;
  out.height = height;
  out.fx = k[0];
  out.fy = k[4];
  out.cx = k[2];
  out.cy = k[5];
  return out;
}

CameraInfo parse_camera_info_json(const std::string& text, const std::string& where) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(where + ": not JSON: " + e.what());
  }
  if (!j.is_object()) throw InputError(where + ": expected a JSON object of CameraInfo fields");
  static const std::set<std::string> known{
      "width", "height", "distortion_model", "d",         "k",  "r",
      "p",     "header", "binning_x",        "binning_y", "roi"};
  for (const auto& [key, value] : j.items())
    if (!known.count(key))
      throw InputError(where + ": unknown key \"" + key +
                       "\" (CameraInfo fields: width, height, distortion_model, d, k, r, p)");
  auto integer = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number_integer())
      throw InputError(where + "." + key + ": expected an integer");
    return j[key].get<int>();
  };
  auto numbers = [&](const char* key, std::size_t n, bool required) {
    std::vector<double> v;
    if (!j.contains(key)) {
      if (required) throw InputError(where + "." + key + ": missing");
      return v;
    }
    if (!j[key].is_array() || (n > 0 && j[key].size() != n))
      throw InputError(where + "." + key + ": expected " +
                       (n > 0 ? std::to_string(n) + " numbers" : std::string("an array")));
    for (std::size_t i = 0; i < j[key].size(); ++i) {
      const json& x = j[key][i];
      if (x.is_null()) {
        v.push_back(std::nan(""));  // JSON has no NaN: null stands for it, and is rejected
        continue;
      }
      if (!x.is_number())
        throw InputError(where + "." + key + "[" + std::to_string(i) + "]: expected a number");
      v.push_back(x.get<double>());
    }
    return v;
  };
  CameraInfo info;
  info.width = integer("width");
  info.height = integer("height");
  if (j.contains("distortion_model")) {
    if (!j["distortion_model"].is_string())
      throw InputError(where + ".distortion_model: expected a string");
    info.distortion_model = j["distortion_model"].get<std::string>();
  }
  info.d = numbers("d", 0, false);
  const auto k = numbers("k", 9, true);
  std::copy(k.begin(), k.end(), info.k.begin());
  if (const auto r = numbers("r", 9, false); !r.empty())
    std::copy(r.begin(), r.end(), info.r.begin());
  if (const auto p = numbers("p", 12, false); !p.empty()) {
    std::copy(p.begin(), p.end(), info.p.begin());
  } else {
    info.p = {info.k[0], info.k[1], info.k[2], 0.0,       info.k[3], info.k[4],
              info.k[5], 0.0,       info.k[6], info.k[7], info.k[8], 0.0};
  }
  info.intrinsics(where);
  return info;
}

std::string camera_info_json(const CameraInfo& info) {
  json j{
      {"width", info.width}, {"height", info.height}, {"distortion_model", info.distortion_model},
      {"d", info.d},         {"k", info.k},           {"r", info.r},
      {"p", info.p}};
  return j.dump();
}

namespace {

// An image's size against the camera info's.
void check_size(const std::string& image, int width, int height, const PinholeIntrinsics& k) {
  if (width != k.width || height != k.height)
    throw InputError(image + ".width x height: " + std::to_string(width) + "x" +
                     std::to_string(height) + " but camera_info is " + std::to_string(k.width) +
                     "x" + std::to_string(k.height));
}

}  // namespace

PinholeIntrinsics validate_frame(const CameraFrame& f) {
  const std::string cam = "camera '" + f.camera + "'";
  if (f.camera.empty()) throw InputError("frame: camera name is empty");
  if (!std::isfinite(f.stamp)) throw InputError(cam + ": stamp is not finite");
  const PinholeIntrinsics k = f.info.intrinsics(cam + ": camera_info");
  const ColorImage& c = f.color;
  if (c.encoding != "rgb8" && c.encoding != "bgr8")
    throw InputError(cam + ": color.encoding: \"" + c.encoding +
                     "\" is not supported (rgb8, bgr8)");
  check_size(cam + ": color", c.width, c.height, k);
  const int step = c.step > 0 ? c.step : 3 * c.width;
  if (step < 3 * c.width)
    throw InputError(cam + ": color.step: " + std::to_string(step) + " is less than 3 * width");
  if (c.data.size() != static_cast<std::size_t>(step) * c.height)
    throw InputError(cam + ": color.data: " + std::to_string(c.data.size()) + " bytes for step " +
                     std::to_string(step) + " x height " + std::to_string(c.height));
  if (f.has_depth()) {
    const DepthImageMm& d = f.depth;
    if (d.encoding != "16UC1")
      throw InputError(cam + ": depth.encoding: \"" + d.encoding +
                       "\" is not supported (16UC1, millimetres)");
    check_size(cam + ": depth", d.width, d.height, k);
    if (d.data.size() != static_cast<std::size_t>(d.width) * d.height)
      throw InputError(cam + ": depth.data: " + std::to_string(d.data.size()) + " values for " +
                       std::to_string(d.width) + "x" + std::to_string(d.height));
  }
  return k;
}

}  // namespace narrate::perception
