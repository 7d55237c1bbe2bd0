#pragma once
// ObjectLocaliser: the object detector and the position filter (paper section V).
//   in:    a frame with its camera pose (or, for tests, one frame's detections)
//   out:   the detections of the frame, the filter's estimate at the frame's stamp,
//          whether it is reliable; the first reliable position and when it came
//   state: the detector's reference weights, the filter's entries, the latched position
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "vsgrasp/perception/object_detector.h"
#include "vsgrasp/perception/position_filter.h"

namespace vsgrasp {

// A region of interest of the object's size, in the base frame (for display: RViz markers).
struct RoiInBase {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     // unit: the cylinder axis estimate
  double width_m = 0, height_m = 0;
  bool matched = false;  // a detection came from it
};

struct LocaliserOutput {
  int detections = 0;                        // this frame's
  std::vector<RoiInBase> rois;               // this frame's ROIs of the object's size (step() only)
  std::optional<PositionEstimate> estimate;  // empty while the filter holds nothing
  bool reliable() const { return estimate && estimate->reliable; }
};

class ObjectLocaliser {
 public:
  ObjectLocaliser(const DetectorParams& d, const PositionFilterParams& f, const ObjectSpec& object,
                  ReferenceDatabase db, std::uint64_t seed);
  void reset();  // a new task: every reference equally likely, no entries, nothing located
  LocaliserOutput step(const RgbdFrame& frame, double t_s);  // detect, then update
  LocaliserOutput update(const std::vector<ObjectDetection>& detections, double stamp_s, double t_s);
  const std::optional<Eigen::Vector3d>& object() const { return object_; }  // the first reliable estimate
  double detectTime_s() const { return detect_time_s_; }                    // task time of it, -1 before

 private:
  ObjectDetector detector_;
  PositionFilter filter_;
  std::optional<Eigen::Vector3d> object_;
  double detect_time_s_ = -1;
};

}  // namespace vsgrasp
