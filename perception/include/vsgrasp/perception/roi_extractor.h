#pragma once
// The ROI pipeline of §III: organised cloud -> depth-edge filter ->
// superpixels -> size/cylinder filter -> ROIs, with per-stage timings and the
// intermediate images of the paper's Fig. "Depth segmentation in six images".
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/param_range.h"
#include "vsgrasp/perception/cylinder_size_filter.h"
#include "vsgrasp/perception/depth_edges.h"
#include "vsgrasp/perception/junction_split.h"
#include "vsgrasp/perception/part_merge.h"
#include "vsgrasp/perception/region_support.h"
#include "vsgrasp/perception/superpixels.h"
#include "vsgrasp/perception/support_plane.h"

namespace vsgrasp {

class ConfigNode;

struct RoiFilterParams {
  int min_pixels = 300, max_pixels = 100000;
  enum class Axis { Auto, Gravity, Pca } axis = Axis::Auto;  // Auto: gravity when the pose is known
  // Without a target object: any region of plausible graspable size.
  double min_width_m = 0.03, max_width_m = 0.25, min_height_m = 0.04, max_height_m = 0.45;
  // With a target object of diameter d and height h: width within d*(1 +- width_tolerance),
  // height within [h * min_visible_height, h * (1 + height_tolerance)] (its bottom may be hidden).
  double width_tolerance = 0.35, min_visible_height = 0.6, height_tolerance = 0.25;
  void validate() const;
  // The ranges validate() and the loader (perception.yaml roi.size_filter) check; min <= max too.
  static constexpr ParamRange kPixels{1, 10000000}, kSizeM{0, 2}, kWidthTolerance{0, 0.99}, kMinVisibleHeight{0.01, 1},
      kHeightTolerance{0, 10};
};

struct RoiParams {
  DepthEdgeParams edges;
  SuperpixelParams superpixels;
  SupportPlaneParams support;    // min_pixels is the size filter's
  JunctionSplitParams junction;  // min_pixels is the size filter's
  PartMergeParams merge;
  RoiFilterParams filter;
  RegionSupportParams region_support;  // require_support is roi.require_support
  std::string camera_profile;          // name in camera_profiles.yaml
};

// Reads the `roi` section of configs/perception.yaml (the camera profile's
// noise is not applied: see applyCameraProfile).
RoiParams parseRoiParams(const ConfigNode& roi_section);
// The profile's nominal noise becomes the fallback of noise-scaled thresholds.
void applyCameraProfile(RoiParams& params, const CameraProfile& profile);
// The profile named `camera_profile` (or params.camera_profile when empty)
// from camera_profiles.yaml beside perception_yaml.
void applyCameraProfile(RoiParams& params, const std::string& perception_yaml, const std::string& camera_profile = "");
// perception.yaml and the camera profile it names (or `camera_profile`, when
// given) from camera_profiles.yaml in the same folder. Throws vsgrasp::Error
// naming the file and field, or the unknown profile.
RoiParams loadRoiParams(const std::string& perception_yaml, const std::string& camera_profile = "");
RoiParams loadRoiParams(const ConfigNode& perception_yaml, const std::string& camera_profile = "");  // loaded

struct RoiStageTimes {
  double edges_ms = 0, superpixels_ms = 0, support_ms = 0, junction_ms = 0, merge_ms = 0, filter_ms = 0,
         region_support_ms = 0, total_ms = 0;
};

// The stages of RoiStageTimes in pipeline order (total excluded), for every
// report of them: JSON key, label, field.
struct RoiStage {
  const char* key;
  const char* label;
  double RoiStageTimes::*ms;
};
inline constexpr RoiStage kRoiStages[] = {{"edges", "edges", &RoiStageTimes::edges_ms},
                                          {"superpixels", "superpixels", &RoiStageTimes::superpixels_ms},
                                          {"support_plane", "support plane", &RoiStageTimes::support_ms},
                                          {"junction_split", "junction split", &RoiStageTimes::junction_ms},
                                          {"merge", "part merge", &RoiStageTimes::merge_ms},
                                          {"filter", "size filter", &RoiStageTimes::filter_ms},
                                          {"region_support", "region support", &RoiStageTimes::region_support_ms}};

struct RoiResult {
  std::vector<Roi> rois;
  cv::Mat depth_m;                 // as filtered
  EdgeThresholdReport thresholds;  // the frame's noise and the thresholds applied
  DepthEdgeImages edges;
  Superpixels superpixels;  // after the support-plane and junction splits
  SupportPlaneReport support;
  JunctionSplitReport junctions;
  std::vector<pcl::PointIndices> clusters;  // superpixels after part merging
  std::vector<std::vector<int>> groups;     // superpixel labels of each cluster
  std::vector<RegionVerdict> verdicts;      // one per cluster
  std::vector<RegionShape> shapes;          // one per cluster (measured ones only)
  RegionSupportReport region_support;
  std::vector<Roi> unsupported;  // of the right size, dropped for standing on nothing (region_support.h)
  RoiStageTimes times;
};

// Keeps its image buffers between frames (no allocation at 30 Hz). One
// extractor per thread: extract() reuses that state.
class RoiExtractor {
 public:
  explicit RoiExtractor(const RoiParams& params);
  ~RoiExtractor();
  RoiExtractor(RoiExtractor&&) noexcept;
  RoiExtractor& operator=(RoiExtractor&&) noexcept;
  // Target object: its size sets the bounds. nullopt: the generic bounds.
  void setObject(const std::optional<ObjectSpec>& object);
  SizeBounds bounds() const;
  const RoiParams& params() const { return params_; }

  // up_in_camera: gravity "up" in the camera frame, if known; focal_px: the
  // camera's focal length, <= 0 to estimate it from the cloud.
  RoiResult extract(const Cloud::ConstPtr& cloud, const std::optional<Eigen::Vector3f>& up_in_camera,
                    double focal_px = 0.0) const;
  // From a frame; "up" from its pose when the pose is known.
  RoiResult extract(const RgbdFrame& frame) const;

 private:
  RoiParams params_;
  std::optional<ObjectSpec> object_;
  struct Workspace;
  std::unique_ptr<Workspace> ws_;
};

// Gravity "up" (base +z) in the frame's camera frame, when its pose is known.
std::optional<Eigen::Vector3f> upInCamera(const RgbdFrame& frame);

}  // namespace vsgrasp
