#pragma once
// A grasp run folder: what `vsgrasp grasp` (and each trial of `vsgrasp
// trials`) leaves behind and vsgrasp-viewer reads. This module is the one
// writer and the one reader of it; the folder carries a format name and
// version so that a reader refuses what it does not understand.
//
// Format "vsgrasp-run", version 1 (kRunFormatName, kRunFormatVersion):
//   run.json       the manifest, written last (a folder without it is not a run):
//                    "format": "vsgrasp-run", "format_version": 1,
//                    "vsgrasp_version": the writer's, "object", "method" ("vgg"|"nvgg"),
//                    "seed", "model_error_mm", "config_dir", "world", "profile",
//                    "distractors" and "faults" (the fault injection SPEC, fault_injection.h)
//                    (added within version 1: absent means harsh, vsgrasp, none, none),
//                    "result": "result.json", "run_log": "run_log.jsonl", "run_log_steps": its lines,
//                    "mcap": "run.mcap" (added within version 1; absent: none),
//                    "images": [{"name", "file"}]            key debug images (PNG),
//                    "snapshots": [{"name", "pcd", "time_s", "stamp_s", "pose_known", "frame_id",
//                                   "T_base_camera" (16 numbers, 4x4 row-major, m),
//                                   "intrinsics": {"width", "height" (px), "fx", "fy", "cx", "cy" (px),
//                                                  "distortion_model", "distortion"},
//                                   "opening_m", "T_base_gripper" (only when the finger spaces were placed)}]
//   result.json    the summary (RunSummary, same key names; plus "success" and the
//                  metadata object/method/model_error_mm/seed/faults for scripts; run.json is
//                  what the reader trusts for those). Added within version 1 (absent: none):
//                  "workspace_violations" (pose commands refused as outside the workspace),
//                  "invalid_frames" (frames not used), "watchdog_s" (the config's), "watchdog":
//                  {"last_valid_frame_s", "stop_s"} (only for "stopped by watchdog"),
//                  "faults_injected" (what the fault wrappers did: FaultCounts' names)
//   run_log.jsonl  one JSON object per control step (StepRecord): "t" (s), "phase",
//                  "object" (base frame, m; absent when none), "object_q", "object_reliable",
//                  "detections", "gripper" (m; absent when none), "gripper_std_m" (for readers:
//                  sqrt of the covariance's diagonal), "gripper_cov_m2" (9 numbers, row-major;
//                  absent when zero), "fingers_seen", "gripper_failure" (absent when empty),
//                  "commanded" (m), "estimated" (m, the controller's estimate of the grasp
//                  centre), "true_gripper" (m, simulation only; absent otherwise), "true_object"
//                  (m, the object's base, simulation only; absent otherwise), "target"
//                  (m; absent when none), "waiting", "perception_ms"; added within version 1
//                  (absent: a valid frame, no stop, no refusal): "frame" (why the frame was
//                  not used: dropped | frozen | late | no depth), "last_valid_t" (s, the last
//                  valid frame, with "frame" or "watchdog_stop"), "watchdog_stop" (true in
//                  the step that stopped the arm), "workspace_refusals" (when > 0)
//   NAME.png       each key image; NAME.pcd each key frame as an organised cloud in the
//                  camera frame (binary_compressed PCD)
//   run.mcap       the run for Foxglove (run_mcap.h): transforms, scene entities, the key
//                  frames' clouds (decimated), the log of phases and outcome. Added within
//                  version 1; the reader does not read it.
// Numbers that are not finite are written as null and read back as NaN.
// A new field a version-1 reader can ignore keeps the version; anything else bumps it.
//
// save() writes the whole folder into a hidden temporary sibling and renames it
// into place, so a failed save leaves nothing at the destination. When the
// destination folder exists already (a trial's folder holding its output.txt,
// a rerun), its run.json is removed first, the new files are moved in, and
// run.json comes last: a save interrupted there leaves a folder the reader
// refuses ("no run.json"), never a mix of two runs that passes for one.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "vsgrasp/grasp/grasp_task.h"

namespace vsgrasp {

inline constexpr const char* kRunFormatName = "vsgrasp-run";
inline constexpr int kRunFormatVersion = 1;

// Who ran what: the run's command-line inputs.
struct RunMetadata {
  std::string object;
  GraspMethod method = GraspMethod::VGG;
  std::uint64_t seed = 1;
  double model_error_mm = 0;        // length of the random camera-arm model error
  std::string world = "harsh";      // simulated conditions (configs/worlds/NAME.yaml; optional in format 1: harsh)
  std::string profile = "vsgrasp";  // method profile's name (configs/profiles/NAME.yaml; optional in format 1: vsgrasp)
  std::vector<std::string> distractors;  // other objects on the table (optional in format 1: none)
  std::string faults;                    // fault injection SPEC (fault_injection.h; optional in format 1: none)
  std::string config_dir;                // absolute when written by `vsgrasp grasp`
  std::string vsgrasp_version;           // of the writer; empty: save() writes this build's
};

// How the run ended (result.json). Distances in mm as the file has them; -1: not measured.
struct RunSummary {
  Outcome outcome = Outcome::Error;
  std::string error;                      // for Outcome::Error
  double time_s = 0, detect_time_s = -1;  // simulated
  double final_error_mm = -1;             // |target - visual (or nominal) gripper| at closing
  double true_final_error_mm = -1;        // |true grasp centre - object axis| horizontally at closing
  Eigen::Vector3d object_truth_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d model_error_vector_m = Eigen::Vector3d::Zero();
  int corrections = 0, waits = 0, unreachable_corrections = 0;
  std::string first_touch;  // "body at t s", empty if none
  double wall_s = 0, perception_ms_median = 0;
  // The simulated world's time (vsgrasp/sim/sim_clock.h): compute "free" or "measured" (empty:
  // not recorded), and with measured the controller's time per control step (ms; -1: none).
  std::string compute;
  double compute_ms_median = -1, compute_ms_max = -1;
  int workspace_violations = 0, invalid_frames = 0;      // GraspResult's
  double watchdog_s = -1;                                // the config's (-1: not recorded)
  double last_valid_frame_s = -1, watchdog_stop_s = -1;  // Outcome::WatchdogStop only
  std::map<std::string, int> faults_injected;            // FaultCounts by name (empty: no faults)
};

struct RunRecord {
  RunMetadata metadata;
  RunSummary summary;
  std::vector<StepRecord> steps;                        // the run log, in order
  std::vector<std::pair<std::string, cv::Mat>> images;  // key debug images (8- or 16-bit, as given)
  std::vector<Snapshot> snapshots;                      // key frames
};

// Collects a run as it happens (the GraspTask callbacks), then saves it.
class RunRecordWriter {
 public:
  explicit RunRecordWriter(RunMetadata metadata);
  void addStep(const StepRecord& s);
  // Deep copies. Names become file names: letters, digits, '_', '-', '.', not
  // starting with '.' (anything else throws vsgrasp::Error); a second image or
  // snapshot of a name replaces the first, as a file of that name would be.
  void addImage(const std::string& name, const cv::Mat& image);
  void addSnapshot(const Snapshot& s);
  void setSummary(const RunSummary& s) { record_.summary = s; }
  void setMetadata(const RunMetadata& m) { record_.metadata = m; }  // what was learnt during the run (its distractors)
  const RunRecord& record() const { return record_; }
  // saveRunRecord(record(), folder).
  void save(const std::string& folder) const;

 private:
  RunRecord record_;
};

// Writes `r` as the run folder `folder` (format above), creating its parents.
// Throws vsgrasp::Error naming the folder (and the file) on failure, leaving
// no partial folder and no temporary behind.
void saveRunRecord(const RunRecord& r, const std::string& folder);

// Before a long run: throws vsgrasp::Error naming `folder` when save() could not
// write there (not a folder, parent not creatable or not writable). Creates the parents.
void checkRunFolderWritable(const std::string& folder);

struct RunLoadOptions {  // what to read besides run.json and result.json (always read)
  bool steps = true, images = true, snapshots = true;
};

// Reads and validates a run folder. Throws vsgrasp::Error naming the folder or
// file: no run.json (an unversioned folder of an older vsgrasp is told apart),
// a foreign format name, a format version other than kRunFormatVersion (the
// version found and the one supported), missing or corrupt files (with the
// line of the run log), a key frame whose cloud disagrees with its intrinsics.
RunRecord loadRunRecord(const std::string& folder, const RunLoadOptions& o = {});

// True when `folder` holds a run.json or the files of an older, unversioned run
// folder (snapshots.json, run_log.jsonl, result.json): loadRunRecord is the
// reader to ask (and it refuses the old ones with a clear message).
bool looksLikeRunFolder(const std::string& folder);

}  // namespace vsgrasp
