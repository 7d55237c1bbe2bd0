#include "vsgrasp/viewer/view_frame.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <deque>
#include <filesystem>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#include "vsgrasp/grasp/run_record.h"
#if VSGRASP_WITH_SIM
#include "vsgrasp/sim/sim_cell.h"
#include "vsgrasp/sim/sim_config.h"
#endif
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/perception/roi_extractor.h"
#include "vsgrasp/perception/segmentation_debug.h"

namespace fs = std::filesystem;

namespace vsgrasp {

std::array<Eigen::Vector3d, 8> OrientedBox::corners() const {
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i)
    c[i] = pose * Eigen::Vector3d(i & 1 ? max.x() : min.x(), i & 2 ? max.y() : min.y(), i & 4 ? max.z() : min.z());
  return c;
}

OrientedBox roiBox(const Roi& roi) {
  OrientedBox b;
  const Eigen::Vector3d c = roi.centroid.cast<double>(), y = roi.axis.cast<double>().normalized();
  Eigen::Vector3d x = y.cross(c.norm() > 1e-9 ? c.normalized() : Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = y.unitOrthogonal();
  x.normalize();
  b.pose.linear().col(0) = x;
  b.pose.linear().col(1) = y;
  b.pose.linear().col(2) = x.cross(y);
  b.pose.translation() = c;
  const double w = roi.width_m / 2, h = roi.height_m / 2;
  b.min = Eigen::Vector3d(-w, -h, -w);
  b.max = Eigen::Vector3d(w, h, w);
  return b;
}

namespace {

// ROIs of a cloud (with the object's size bounds when given) and the segmentation panels.
class RoiOverlays {
 public:
  explicit RoiOverlays(const ViewOptions& o) : extractor_(loadRoiParams(o.config_dir + "/perception.yaml")) {
    if (!o.object.empty()) extractor_.setObject(loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object));
  }
  void add(ViewFrame& v, const cv::Mat& color, const std::optional<Eigen::Vector3f>& up) const {
    const RoiResult r = extractor_.extract(v.cloud, up);
    v.rois = r.rois;
    for (const Roi& roi : r.rois) v.roi_boxes.push_back(roiBox(roi));
    for (auto& [name, img] : renderSegmentationFigure(color, r).panels) v.images.emplace_back(name, img);
  }

 private:
  RoiExtractor extractor_;
};

ViewFrame fromFrame(const RgbdFrame& f, const std::string& name, const RoiOverlays& rois) {
  ViewFrame v;
  v.name = name;
  v.cloud = frameToCloud(f);
  v.intrinsics = f.intrinsics;
  rois.add(v, f.color, upInCamera(f));
  return v;
}

// Recorded frames, read once and kept so that "previous" works on forward-only sources.
class DatasetViewSource : public ViewSource {
 public:
  DatasetViewSource(const std::string& path, const ViewOptions& o) : source_(openFrameSource(path)), rois_(o) {}
  std::size_t size() const override { return source_->size() >= 0 ? std::size_t(source_->size()) : frames_.size(); }
  ViewFrame frame(std::size_t i) override {
    while (frames_.size() <= i) {
      auto f = source_->next();
      if (!f)
        throw Error(source_->describe() + ": no frame " + std::to_string(i) + " (the source has " +
                    std::to_string(frames_.size()) + ")");
      frames_.push_back(std::move(*f));
    }
    return fromFrame(frames_[i], source_->describe() + " #" + std::to_string(i), rois_);
  }
  std::string describe() const override { return source_->describe(); }

 private:
  std::unique_ptr<FrameSource> source_;
  std::vector<RgbdFrame> frames_;
  RoiOverlays rois_;
};

// The key frames of a `vsgrasp grasp` run (run_record.h) with the run log's estimates.
class RunViewSource : public ViewSource {
 public:
  RunViewSource(const fs::path& dir, ViewOptions o) : dir_(dir), run_(loadRunRecord(dir.string())) {
    if (run_.snapshots.empty())
      throw Error(dir.string() + ": a grasp run without key frames; rerun `vsgrasp grasp` without --no-clouds");
    if (o.config_dir.empty()) o.config_dir = run_.metadata.config_dir;
    if (o.config_dir.empty() || !fs::exists(o.config_dir + "/robot.yaml")) o.config_dir = defaultConfigDir();
    if (o.object.empty()) o.object = run_.metadata.object;
    robot_ = loadRobotModel(o.config_dir + "/robot.yaml");
    if (!o.object.empty()) object_ = loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object);
    rois_ = std::make_unique<RoiOverlays>(o);
    for (auto& [name, img] : run_.images) {  // the viewer shows BGR
      if (img.depth() != CV_8U) continue;
      if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
      if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
      if (img.channels() == 3) images_.emplace_back(name, img);
    }
    std::sort(images_.begin(), images_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  }
  std::size_t size() const override { return run_.snapshots.size(); }
  std::string describe() const override {
    return "grasp run " + dir_.string() + " (" + toString(run_.metadata.method) + ", " + run_.metadata.object + ", " +
           std::to_string(size()) + " key frames, " + std::to_string(run_.steps.size()) + " logged steps)";
  }
  ViewFrame frame(std::size_t i) override {
    if (i >= size()) throw Error(dir_.string() + ": no key frame " + std::to_string(i));
    const Snapshot& s = run_.snapshots[i];
    ViewFrame v;
    v.name = "run " + dir_.filename().string() + ": " + s.name + " at " + std::to_string(s.time_s).substr(0, 5) + " s";
    v.cloud = frameToCloud(s.frame);
    v.intrinsics = s.frame.intrinsics;
    const Eigen::Isometry3d T_cb = s.frame.T_base_camera.inverse();
    rois_->add(v, s.frame.color, (T_cb.linear() * Eigen::Vector3d::UnitZ()).cast<float>());
    addEstimates(v, T_cb, s.time_s);
    if (s.T_base_gripper) {
      const FingerGeometry fg = fingerGeometry(robot_.gripper, s.opening_m);
      for (int f = 1; f <= 2; ++f) {
        const FingerSpace e = fingerSpace(fg, f);
        v.finger_spaces.push_back({T_cb * *s.T_base_gripper, e.min, e.max});
      }
    }
    v.images.insert(v.images.end(), images_.begin(), images_.end());
    return v;
  }

 private:
  // The estimates logged at (or last before) time t, and the whole gripper path.
  void addEstimates(ViewFrame& v, const Eigen::Isometry3d& T_cb, double t) const {
    const StepRecord* at = nullptr;
    for (const StepRecord& step : run_.steps) {
      if (step.gripper) v.gripper_path.push_back(T_cb * *step.gripper);
      if (step.time_s <= t + 1e-9) at = &step;
    }
    if (at && at->object_reliable && at->object && object_) {
      const Eigen::Vector3d mid = *at->object;  // E(F): the axis at mid-height
      CylinderOverlay c;
      c.base = T_cb * (mid - Eigen::Vector3d(0, 0, object_->height_m / 2));
      c.axis = T_cb.linear() * Eigen::Vector3d(0, 0, object_->height_m);
      c.radius_m = object_->diameter_m / 2;
      v.object = c;
    }
    if (at && at->gripper) {
      GripperOverlay g;
      g.position = T_cb * *at->gripper;
      g.covariance = T_cb.linear() * at->gripper_cov * T_cb.linear().transpose();
      v.gripper = g;
    }
  }

  fs::path dir_;
  RunRecord run_;
  RobotModel robot_;
  std::optional<ObjectSpec> object_;
  std::unique_ptr<RoiOverlays> rois_;
  std::vector<std::pair<std::string, cv::Mat>> images_;
};

// A live camera: each index past the last grabs a new frame.
class LiveViewSource : public ViewSource {
 public:
  // `owner` keeps alive what the camera needs (the simulated cell), if anything.
  LiveViewSource(std::shared_ptr<void> owner, std::unique_ptr<RgbdCamera> camera, const ViewOptions& o)
      : owner_(std::move(owner)), camera_(std::move(camera)), rois_(o) {}
  bool live() const override { return true; }
  std::size_t size() const override { return frames_.size(); }
  ViewFrame frame(std::size_t i) override {
    while (frames_.size() <= i) frames_.push_back(camera_->grab());
    return fromFrame(frames_[i], camera_->name() + " #" + std::to_string(i), rois_);
  }
  std::string describe() const override { return "live: " + camera_->name(); }

 private:
  std::shared_ptr<void> owner_;
  std::unique_ptr<RgbdCamera> camera_;
  std::deque<RgbdFrame> frames_;
  RoiOverlays rois_;
};

}  // namespace

std::unique_ptr<ViewSource> openViewSource(const std::string& what, const ViewOptions& options) {
  ViewOptions o = options;
  if (o.config_dir.empty()) o.config_dir = defaultConfigDir();
  if (what == "sim") {
#if VSGRASP_WITH_SIM
    const SimConfig sim = loadSimConfig(o.config_dir);
    const ObjectCatalog objects = loadObjectCatalog(o.config_dir + "/objects.yaml");
    const std::string object = objects.nameOr(o.object);
    objects.find(object);
    auto cell = std::make_shared<SimCell>(sim, objects, o.seed);
    cell->placeObject(object);
    cell->world().step(50);
    auto camera = std::make_unique<SimCamera>(*cell);
    return std::make_unique<LiveViewSource>(std::move(cell), std::move(camera), o);
#else
    throw Error("sim: this viewer was built without the MuJoCo simulation (VSGRASP_WITH_SIM=OFF)");
#endif
  }
  if (what == "openni2") return std::make_unique<LiveViewSource>(nullptr, std::make_unique<OpenNI2Camera>(), o);
  const fs::path p(what);
  if (looksLikeRunFolder(what)) return std::make_unique<RunViewSource>(p, o);  // refuses old, unversioned ones
  return std::make_unique<DatasetViewSource>(what, o);
}

}  // namespace vsgrasp
