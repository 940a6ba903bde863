#pragma once
// The words of the scene description that carry values, shared by its writer
// (describe_scene) and its reader (offline::parse_scene_text). An object or gripper line is
// "- <head>" followed by "; <key><value>" segments.

#include <string_view>

namespace narrate::language::scene_text {

inline constexpr std::string_view kSegment = "; ";
inline constexpr std::string_view kFrameOf = "frame of ";              ///< + parent name
inline constexpr std::string_view kHalfExtents = "half extents ";      ///< + [x, y, z]
inline constexpr std::string_view kCentredAt = " centred at ";         ///< + [x, y, z]
inline constexpr std::string_view kRimHeight = "rim height ";          ///< + m
inline constexpr std::string_view kFloorHeight = "floor height ";      ///< + m
inline constexpr std::string_view kInnerRadius = "inner radius ";      ///< + m
inline constexpr std::string_view kOuterRadius = "outer radius ";      ///< + m
inline constexpr std::string_view kBasin = "basin half extents ";      ///< + [x, y, z] ...
inline constexpr std::string_view kHand = "hand half extents ";        ///< + [x, y, z] ...
inline constexpr std::string_view kSpeedLimit = "Speed limit: ";       ///< + m/s per axis
inline constexpr std::string_view kYawRateLimit = "yaw rate limit: ";  ///< + rad/s

}  // namespace narrate::language::scene_text
