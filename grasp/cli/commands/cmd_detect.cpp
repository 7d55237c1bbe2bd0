// `vsgrasp detect FRAMES... --db FILE [--object NAME] [--out DIR] [--json]`:
// object detection (paper §IV: ROIs -> SURF -> probabilistic reference
// database) and the position filter (§V) over a recorded sequence.
//
// Frames are taken in the order given (each path in its own order: PCD files
// sorted by name, TUM by stamp) and form one sequence; a path whose stamps
// start before the previous path ended is shifted to follow it, so the
// filter's ages T - t_i stay positive. On labelled PCD frames (mOSD) every
// ROI is compared with the labelled objects, so hits can be counted.
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>

#include "command_registry.h"
#include "frame_options.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/perception/object_detector.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

struct DetectOptions : CommonOptions {
  std::vector<std::string> frames;
  std::string db, object, out, profile = kDefaultProfile;
  std::uint64_t seed = 1;
  bool all_references = false;
};

// The labelled object (label / 10 * 10, a multiple of 10 >= 20) an ROI lies on
// best, by IoU of its pixels with the object's labelled pixels.
struct Overlap {
  int label = 0;           // 0: on no labelled object
  double iou = 0;          // |ROI & object| / |ROI | object|
  double containment = 0;  // |ROI & object| / |ROI|: a partial view of the object
};

Overlap overlapWithLabels(const Roi& roi, const std::vector<std::uint32_t>& labels,
                          const std::map<int, int>& object_pixels) {
  std::map<int, int> inter;
  for (const auto i : roi.indices)
    if (std::size_t(i) < labels.size() && labels[std::size_t(i)] >= 20) ++inter[int(labels[std::size_t(i)] / 10 * 10)];
  Overlap best;
  const double n = double(roi.indices.size());
  for (const auto& [label, k] : inter) {
    const double iou = double(k) / (n + object_pixels.at(label) - k);
    if (iou > best.iou) best = {label, iou, double(k) / n};
  }
  return best;
}

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json box(const cv::Rect& r) { return {r.x, r.y, r.width, r.height}; }

nlohmann::json estimateJson(const std::optional<PositionEstimate>& e) {
  if (!e) return nullptr;
  return {
      {"E", vec(e->position)}, {"Q", e->q}, {"axis", vec(e->axis)}, {"entries", e->entries}, {"reliable", e->reliable}};
}

// A frame's labels (mOSD PCD frames; empty otherwise) and how its ROIs lie on them.
struct FrameLabels {
  std::vector<std::uint32_t> labels;
  std::map<int, int> object_pixels;  // labelled objects: pixels with depth
  std::vector<Overlap> overlaps;     // per ROI
  bool empty() const { return labels.empty(); }
  nlohmann::json overlapJson(int roi) const {
    if (labels.empty()) return nullptr;
    const Overlap& v = overlaps[std::size_t(roi)];
    return {{"label", v.label}, {"iou", v.iou}, {"containment", v.containment}};
  }
};

FrameLabels frameLabels(std::vector<std::uint32_t> labels, const RgbdFrame& frame, const FrameDetections& d) {
  FrameLabels l;
  l.labels = std::move(labels);
  for (std::size_t i = 0; i < l.labels.size(); ++i)
    if (l.labels[i] >= 20 && std::isfinite(frame.depth.ptr<float>()[i])) ++l.object_pixels[int(l.labels[i] / 10 * 10)];
  for (const Roi& roi : d.regions)
    l.overlaps.push_back(l.empty() ? Overlap{} : overlapWithLabels(roi, l.labels, l.object_pixels));
  return l;
}

nlohmann::json frameJson(const std::string& file, const RgbdFrame& frame, const FrameDetections& d,
                         const FrameLabels& l, const std::optional<PositionEstimate>& estimate) {
  nlohmann::json rois = nlohmann::json::array();
  for (std::size_t i = 0; i < d.regions.size(); ++i) {
    const Roi& r = d.regions[i];
    nlohmann::json j = {{"id", i + 1},
                        {"bbox", box(r.bbox)},
                        {"pixels", r.pixel_count},
                        {"width_m", r.width_m},
                        {"height_m", r.height_m}};
    if (!l.empty()) j["on_label"] = l.overlapJson(int(i));
    rois.push_back(j);
  }
  nlohmann::json dets = nlohmann::json::array();
  for (std::size_t i = 0; i < d.detections.size(); ++i) {
    const ObjectDetection& x = d.detections[i];
    nlohmann::json j = {{"h", vec(x.h)},
                        {"q", x.q},
                        {"t", x.t},
                        {"a", vec(x.a)},
                        {"roi", d.detection_roi[i] + 1},
                        {"bbox", box(d.regions[std::size_t(d.detection_roi[i])].bbox)},
                        {"reference", d.detection_reference[i]}};
    if (!l.empty()) j["on_label"] = l.overlapJson(d.detection_roi[i]);
    dets.push_back(j);
  }
  nlohmann::json fj = {
      {"frame", file},
      {"stamp", frame.stamp_s},
      {"frame_of_positions", frame.pose_known ? "robot base" : "camera"},
      {"rois", rois},
      {"detections", dets},
      {"times_ms",
       {{"rois", d.roi_ms}, {"features", d.features_ms}, {"matching", d.matching_ms}, {"total", d.total_ms}}}};
  if (!l.empty()) {
    nlohmann::json objs = nlohmann::json::object();
    for (const auto& [label, n] : l.object_pixels) objs[std::to_string(label)] = n;
    fj["labelled_objects_px"] = objs;
  }
  fj["filter"] = estimateJson(estimate);
  return fj;
}

void printEstimate(const char* what, const std::optional<PositionEstimate>& e, const char* none) {
  if (e)
    std::printf("%s: E(F) (%.3f, %.3f, %.3f) m, Q(F) %.4f, %d entries, %s\n", what, e->position.x(), e->position.y(),
                e->position.z(), e->q, e->entries, e->reliable ? "reliable" : "not reliable");
  else
    std::printf("%s: %s\n", what, none);
}

void printFrame(const std::string& file, const RgbdFrame& frame, const FrameDetections& d, const FrameLabels& l,
                const std::optional<PositionEstimate>& estimate) {
  std::printf("%s t=%.3f s: %d ROIs, %zu detections (%.1f ms)%s\n", file.c_str(), frame.stamp_s, d.rois,
              d.detections.size(), d.total_ms, frame.pose_known ? "" : " [camera frame]");
  for (std::size_t i = 0; i < d.detections.size(); ++i) {
    const ObjectDetection& x = d.detections[i];
    const Roi& r = d.regions[std::size_t(d.detection_roi[i])];
    std::printf(
        "  detection %zu: h (%.3f, %.3f, %.3f) m, q %.0f, a (%.2f, %.2f, %.2f), ROI %d bbox %d,%d %dx%d, "
        "reference %d",
        i + 1, x.h.x(), x.h.y(), x.h.z(), x.q, x.a.x(), x.a.y(), x.a.z(), d.detection_roi[i] + 1, r.bbox.x, r.bbox.y,
        r.bbox.width, r.bbox.height, d.detection_reference[i]);
    if (!l.empty()) {
      const Overlap& v = l.overlaps[std::size_t(d.detection_roi[i])];
      if (v.label)
        std::printf(", on label %d (IoU %.2f, %.0f %% of the ROI)", v.label, v.iou, 100 * v.containment);
      else
        std::printf(", on no labelled object");
    }
    std::printf("\n");
  }
  printEstimate("  filter", estimate, "empty");
}

// The sequence's frames through the detector and the filter.
struct SequenceRun {
  nlohmann::json frames_json = nlohmann::json::array();
  int frames = 0, with_detection = 0, labelled_frames = 0;
  bool pose_unknown = false, pose_known = false;
  std::optional<PositionEstimate> estimate;
};

SequenceRun runSequence(const DetectOptions& o, ObjectDetector& detector, PositionFilter& filter) {
  const FrameSourceOptions source_options = o.frameSource();
  SequenceRun s;
  double last_stamp = -INFINITY;
  for (const std::string& path : o.frames) {
    auto source = openFrameSource(path, source_options);
    const auto* pcd_source = dynamic_cast<const PcdFolderSource*>(source.get());
    double offset_s = 0;
    bool first = true;
    while (auto frame = source->next()) {
      if (first && frame->stamp_s <= last_stamp) offset_s = last_stamp + 1.0 / 30.0 - frame->stamp_s;
      first = false;
      frame->stamp_s += offset_s;
      last_stamp = frame->stamp_s;
      (frame->pose_known ? s.pose_known : s.pose_unknown) = true;
      const std::string file = pcd_source ? pcd_source->lastFile() : path + "#" + std::to_string(s.frames);
      const FrameDetections d = detector.detect(*frame);
      for (const ObjectDetection& x : d.detections) filter.add(x);
      s.estimate = filter.estimate(frame->stamp_s);
      ++s.frames;
      s.with_detection += !d.detections.empty();
      const FrameLabels l =
          frameLabels(pcd_source ? pcd_source->lastLabels() : std::vector<std::uint32_t>{}, *frame, d);
      s.labelled_frames += !l.empty();
      s.frames_json.push_back(frameJson(file, *frame, d, l, s.estimate));
      if (!o.json) printFrame(file, *frame, d, l, s.estimate);
    }
  }
  if (s.frames == 0) {
    std::string list;
    for (const auto& f : o.frames) list += (list.empty() ? "" : ", ") + f;
    throw Error("detect: the sequence (" + list + ") holds no frames");
  }
  return s;
}

void runDetect(const DetectOptions& o) {
  const std::string cfg = o.config_dir + "/perception.yaml";
  const MethodProfile profile = loadMethodProfile(o.profile, o.config_dir);
  const ConfigNode perception = perceptionConfig(o.config_dir, profile);
  ReferenceDatabase db = ReferenceDatabase::load(o.db);
  const std::string name = o.object.empty() ? db.object : o.object;
  const ObjectSpec object = loadObjectCatalog(o.config_dir + "/objects.yaml").find(name);
  if (db.count(object.name) == 0) {
    std::string held;
    for (const std::string& n : db.objects()) held += (held.empty() ? "'" : ", '") + n + "'";
    throw Error(o.db + ": the database holds no reference of --object '" + object.name + "' (it holds " + held + ")");
  }
  DetectorParams p = loadDetectorParams(perception);
  if (!o.camera_profile.empty()) applyCameraProfile(p.roi, cfg, o.camera_profile);
  if (o.all_references) p.database.mode = DatabaseParams::Mode::All;
  const std::size_t references = db.count(object.name);
  ObjectDetector detector(p, object, std::move(db), o.seed);
  PositionFilter filter(loadPositionFilterParams(perception));
  if (!o.json)
    std::printf("detect %s with %s (%zu references, %s database); %s\n", object.name.c_str(), o.db.c_str(), references,
                p.database.mode == DatabaseParams::Mode::All ? "all references each frame" : "probabilistic",
                describeProfile(profile).c_str());
  const SequenceRun s = runSequence(o, detector, filter);
  const std::string positions = s.pose_known && s.pose_unknown
                                    ? "mixed: robot base frame where the pose is known, else camera frame"
                                : s.pose_known ? "robot base frame"
                                               : "camera frame (the frames have no camera pose)";
  nlohmann::json doc = {
      {"object", object.name},
      {"profile", profile.name},
      {"database", o.db},
      {"references", references},
      {"database_mode", p.database.mode == DatabaseParams::Mode::All ? "all" : "probabilistic"},
      {"positions_in", positions},
      {"frames", s.frames_json},
      {"summary",
       {{"frames", s.frames}, {"frames_with_detection", s.with_detection}, {"labelled_frames", s.labelled_frames}}}};
  doc["estimate"] = estimateJson(s.estimate);
  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec) throw Error(o.out + ": cannot create output folder: " + ec.message());
    writeFileAtomically((fs::path(o.out) / "detections.json").string(), doc.dump(2) + "\n");
  }
  if (o.json) {
    printJson(doc);
    return;
  }
  std::printf("%d frames, %d with a detection; positions in the %s\n", s.frames, s.with_detection, positions.c_str());
  printEstimate("final estimate", s.estimate, "none (no detection)");
  if (!o.out.empty()) std::printf("wrote %s\n", (fs::path(o.out) / "detections.json").string().c_str());
}

}  // namespace

const CommandRegistration kDetectCommand{
    {"detect", "Object detection and the position filter on recorded frames (paper IV-V)",
     kRoiFrameSource | kConfigDir | kJson, "print detections.json's contents"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<DetectOptions>();
      cmd->add_option("FRAMES", o->frames,
                      "PCD files/folders, TUM or PNG-pair folders, ROS bags: one sequence, in this order")
          ->required();
      cmd->add_option("--db", o->db, "reference database (vsgrasp db build)")->required();
      cmd->add_option("--object", o->object, "object (configs/objects.yaml); default: the database's");
      cmd->add_option("--out", o->out, "write detections.json here");
      cmd->add_flag("--all-references", o->all_references, "match every reference each frame (database.mode all)");
      cmd->add_option("--seed", o->seed, "seed of the probabilistic database's draws")->capture_default_str();
      cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd->callback([o] { runDetect(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
