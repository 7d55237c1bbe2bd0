#pragma once
// run.mcap: a grasp run (run_record.h) as an MCAP file that Foxglove opens as it
// is: Foxglove's well-known schemas (encoding "jsonschema") and JSON messages,
// zstd chunks, indexed, with a summary so that Foxglove can seek. Profile "".
//
// Time: the task's time since its start (StepRecord::time_s, Snapshot::time_s,
// simulated in a simulated run) in nanoseconds, for log and publish time and the
// messages' timestamps alike; Foxglove shows it as seconds after 1970-01-01.
//
// Frames: "base" (the arm's base) is the root; a key frame's camera is its frame_id.
//   /tf            foxglove.FrameTransform: base -> camera at each key frame
//                  (T_base_camera); base -> gripper at each key frame that placed
//                  the finger spaces (T_base_gripper); per step base -> gripper_tracked
//                  (the gripper estimate), gripper_commanded, gripper_estimated and,
//                  in simulation, gripper_true (positions only: the log has no rotation)
//   /scene         foxglove.SceneUpdate, entities in "base": per step "object" (the
//                  estimate: a cylinder of the object's size, a sphere when unknown),
//                  "roi/N" (Detect's ROIs), "gripper" (the estimate, an ellipsoid of
//                  2 sigma of its covariance), "target", "true_object" (simulation),
//                  each living until the next step; per key frame with T_base_gripper
//                  "E1", "E2" (the finger spaces), living until the next key frame
//   /camera/points foxglove.PointCloud per key frame in its camera frame, every
//                  2nd pixel each way or fewer (at most kRunMcapMaxPoints): x, y, z
//                  float32, red, green, blue, alpha uint8
//   /log           foxglove.Log: each phase change (INFO), then the outcome (INFO
//                  when the object was lifted, else ERROR, with the error if any)
// and an MCAP metadata record "vsgrasp-run": the run's metadata and outcome.
#include <cstddef>
#include <optional>
#include <string>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/grasp/run_record.h"

namespace vsgrasp {

inline constexpr std::size_t kRunMcapMaxPoints = 80000;  // a key frame's cloud at most

// What the run log does not hold: the object's size and the finger geometry.
struct RunMcapGeometry {
  std::optional<ObjectSpec> object;        // none: the object estimate is a sphere
  std::optional<GripperGeometry> gripper;  // none: no E1/E2
};

// From `m.config_dir` (as the viewer reads a run): objects.yaml's `m.object`,
// robot.yaml's gripper with the profile's finger-space margin. What cannot be
// read is left out (a record from another machine still gets its run.mcap).
RunMcapGeometry runMcapGeometry(const RunMetadata& m);

// Writes `r` as the MCAP `path` (the format above), the geometry from
// runMcapGeometry(r.metadata). Throws vsgrasp::Error naming `path`; nothing is
// left at `path` then.
void writeRunMcap(const RunRecord& r, const std::string& path);
void writeRunMcap(const RunRecord& r, const std::string& path, const RunMcapGeometry& geometry);

}  // namespace vsgrasp
