#pragma once
// The frame-source options (declared once, command_registry.cpp): --organise,
// --topic, and --camera-profile where the ROI stage runs on the frames.
//
// `--organise SPEC` for every command that reads frames: unorganised PCD
// files (W x 1 lists of a pinhole frame's points) are re-projected onto the
// pixel grid of SPEC = fx,fy,cx,cy,W,H or `kinect` (clouds/organise.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <optional>
#include <string>

#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/organise.h"

namespace vsgrasp::cli {

inline void addOrganiseOption(CLI::App* cmd, std::string& spec) {
  cmd->add_option("--organise", spec,
                  "re-project unorganised PCD files (W x 1 point lists) onto a pinhole grid: fx,fy,cx,cy,W,H (px) or "
                  "kinect (525,525,319.5,239.5,640,480); organised files are read as they are");
}

// nullopt for an empty spec; throws vsgrasp::Error naming --organise and the value.
inline std::optional<PinholeIntrinsics> organiseIntrinsics(const std::string& spec) {
  if (spec.empty()) return std::nullopt;
  return parsePinholeSpec(spec, "--organise");
}

// Prints what re-projection dropped on stderr (stdout may be JSON).
inline void reportOrganised(const std::string& file, const OrganiseStats& s, const PinholeIntrinsics& k) {
  std::fprintf(stderr, "%s: organised %s\n", file.c_str(), describe(s, k).c_str());
}

// mOSD labels: 0 NaN, 1-9 table parts, 10k..10k+9 the parts of object k. A
// multiple of 10 selects all parts of its object, any other label itself.
inline bool mosdLabelSelects(std::uint32_t label, int selected) {
  return selected % 10 == 0 ? int(label / 10) == selected / 10 : int(label) == selected;
}

inline FrameSourceOptions frameSourceOptions(const std::string& spec, const std::string& topic = "") {
  FrameSourceOptions o;
  o.organise = organiseIntrinsics(spec);
  if (o.organise) {
    const PinholeIntrinsics k = *o.organise;
    o.on_organise = [k](const std::string& file, const OrganiseStats& s) { reportOrganised(file, s, k); };
  }
  o.topic = topic;
  return o;
}

// `--topic` for every command that reads frames: which stream of a ROS bag
// (drivers/rosbag/include/vsgrasp/rosbag/bag_frame_source.h).
inline void addTopicOption(CLI::App* cmd, std::string& topic) {
  cmd->add_option("--topic", topic,
                  "ROS bag or ROS 2 recording: an organised PointCloud2 topic (e.g. /camera/depth_registered/points), "
                  "or COLOR,DEPTH[,INFO] "
                  "Image topics (e.g. /camera/color/image_raw,/camera/aligned_depth_to_color/image_raw; CameraInfo "
                  "from the depth topic's namespace unless INFO names it); default: the only PointCloud2 topic");
}

// `--camera-profile` for every command that runs the ROI stage on the frames
// it reads: the sensor whose noise model the depth-edge thresholds use.
inline void addCameraProfileOption(CLI::App* cmd, std::string& profile) {
  cmd->add_option("--camera-profile", profile,
                  "camera profile in configs/camera_profiles.yaml whose noise model the ROI stage uses (e.g. "
                  "kinect_v1); default: perception.yaml's roi.camera_profile");
}

}  // namespace vsgrasp::cli
