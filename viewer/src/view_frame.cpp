#include "vsgrasp/viewer/view_frame.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <deque>
#include <filesystem>
#include <fstream>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/drivers/rgbd_camera.h"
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
  std::size_t size() const override {
    return source_->size() >= 0 ? std::size_t(source_->size()) : frames_.size();
  }
  ViewFrame frame(std::size_t i) override {
    while (frames_.size() <= i) {
      auto f = source_->next();
      if (!f) throw Error(source_->describe() + ": no frame " + std::to_string(i) + " (the source has " +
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

Eigen::Isometry3d poseFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 16) throw Error(where + ": expected a 4x4 row-major pose (16 numbers)");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) {
    if (!j[i].is_number()) throw Error(where + ": pose entries must be numbers");
    m(i / 4, i % 4) = j[i].get<double>();
  }
  Eigen::Isometry3d T;
  T.matrix() = m;
  return T;
}

Eigen::Vector3d vec3(const nlohmann::json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

// The key frames of a `vsgrasp grasp` run with the run log's estimates.
class RunViewSource : public ViewSource {
 public:
  RunViewSource(const fs::path& dir, ViewOptions o) : dir_(dir) {
    const fs::path file = dir / "snapshots.json";
    std::ifstream in(file);
    if (!in) throw Error(file.string() + ": cannot open");
    try {
      in >> run_;
      run_.at("snapshots").get<std::vector<nlohmann::json>>();
    } catch (const nlohmann::json::exception& e) {
      throw Error(file.string() + ": not a grasp run's snapshots.json (" + e.what() + ")");
    }
    if (run_["snapshots"].empty()) throw Error(file.string() + ": the run kept no frame (run with a newer vsgrasp grasp)");
    if (o.config_dir.empty()) o.config_dir = run_.value("config_dir", defaultConfigDir());
    if (!fs::exists(o.config_dir + "/robot.yaml")) o.config_dir = defaultConfigDir();
    if (o.object.empty()) o.object = run_.value("object", "");
    options_ = o;
    robot_ = loadRobotModel(o.config_dir + "/robot.yaml");
    if (!o.object.empty()) object_ = loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object);
    rois_ = std::make_unique<RoiOverlays>(o);
    std::ifstream log(dir / "run_log.jsonl");
    std::string line;
    int n = 0;
    while (std::getline(log, line)) {
      ++n;
      if (line.empty()) continue;
      try {
        steps_.push_back(nlohmann::json::parse(line));
      } catch (const nlohmann::json::exception&) {
        throw Error((dir / "run_log.jsonl").string() + ":" + std::to_string(n) + ": not a JSON object");
      }
    }
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".png") pngs_.push_back(e.path());
    std::sort(pngs_.begin(), pngs_.end());
  }
  std::size_t size() const override { return run_["snapshots"].size(); }
  std::string describe() const override {
    return "grasp run " + dir_.string() + " (" + run_.value("method", "?") + ", " + run_.value("object", "?") + ", " +
           std::to_string(size()) + " key frames, " + std::to_string(steps_.size()) + " logged steps)";
  }
  ViewFrame frame(std::size_t i) override {
    if (i >= size()) throw Error(dir_.string() + ": no key frame " + std::to_string(i));
    const nlohmann::json& s = run_["snapshots"][i];
    const std::string where = (dir_ / "snapshots.json").string() + ": snapshots[" + std::to_string(i) + "]";
    ViewFrame v;
    try {
      v.name = "run " + dir_.filename().string() + ": " + s.at("name").get<std::string>() + " at " +
               std::to_string(s.at("time_s").get<double>()).substr(0, 5) + " s";
      v.cloud = readOrganizedPcd((dir_ / s.at("pcd").get<std::string>()).string()).cloud;
      const auto& k = s.at("intrinsics");
      v.intrinsics.fx = k.at("fx"), v.intrinsics.fy = k.at("fy"), v.intrinsics.cx = k.at("cx"), v.intrinsics.cy = k.at("cy");
      v.intrinsics.width = k.at("width"), v.intrinsics.height = k.at("height");
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + ": " + e.what());
    }
    if (int(v.cloud->width) != v.intrinsics.width || int(v.cloud->height) != v.intrinsics.height)
      throw Error(where + ": the cloud is " + std::to_string(v.cloud->width) + "x" + std::to_string(v.cloud->height) +
                  ", the intrinsics say " + std::to_string(v.intrinsics.width) + "x" + std::to_string(v.intrinsics.height));
    const Eigen::Isometry3d T_base_camera = poseFromJson(s["T_base_camera"], where + ".T_base_camera");
    const Eigen::Isometry3d T_cb = T_base_camera.inverse();
    const double t = s["time_s"].get<double>();
    const cv::Mat color = cloudToFrame(*v.cloud, v.intrinsics, where).color;
    rois_->add(v, color, (T_cb.linear() * Eigen::Vector3d::UnitZ()).cast<float>());
    // The estimates logged at (or last before) the snapshot, and the whole gripper path.
    const nlohmann::json* at = nullptr;
    for (const auto& step : steps_) {
      if (step.contains("gripper")) v.gripper_path.push_back(T_cb * vec3(step["gripper"]));
      if (step.value("t", 1e9) <= t + 1e-9) at = &step;
    }
    if (at && at->value("object_reliable", false) && at->contains("object") && object_) {
      const Eigen::Vector3d mid = vec3((*at)["object"]);  // E(F): the axis at mid-height
      CylinderOverlay c;
      c.base = T_cb * (mid - Eigen::Vector3d(0, 0, object_->height_m / 2));
      c.axis = T_cb.linear() * Eigen::Vector3d(0, 0, object_->height_m);
      c.radius_m = object_->diameter_m / 2;
      v.object = c;
    }
    if (at && at->contains("gripper") && at->contains("gripper_std_m")) {
      GripperOverlay g;
      g.position = T_cb * vec3((*at)["gripper"]);
      const Eigen::Vector3d sd = vec3((*at)["gripper_std_m"]);
      g.covariance = T_cb.linear() * sd.cwiseAbs2().asDiagonal() * T_cb.linear().transpose();
      v.gripper = g;
    }
    if (s.contains("T_base_gripper")) {
      const Eigen::Isometry3d T_cg = T_cb * poseFromJson(s["T_base_gripper"], where + ".T_base_gripper");
      const FingerGeometry fg = fingerGeometry(robot_.gripper, s.value("opening_m", robot_.gripper.max_opening_m));
      for (int f = 1; f <= 2; ++f) {
        const FingerSpace e = fingerSpace(fg, f);
        v.finger_spaces.push_back({T_cg, e.min, e.max});
      }
    }
    for (const fs::path& p : pngs_) {
      cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
      if (!img.empty()) v.images.emplace_back(p.stem().string(), img);
    }
    return v;
  }

 private:
  fs::path dir_;
  nlohmann::json run_;
  ViewOptions options_;
  RobotModel robot_;
  std::optional<ObjectSpec> object_;
  std::unique_ptr<RoiOverlays> rois_;
  std::vector<nlohmann::json> steps_;
  std::vector<fs::path> pngs_;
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
    const std::string object = o.object.empty() ? "water_bottle" : o.object;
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
  if (fs::is_directory(p) && fs::exists(p / "snapshots.json")) return std::make_unique<RunViewSource>(p, o);
  if (fs::is_directory(p) && fs::exists(p / "run_log.jsonl"))
    throw Error(what + ": a grasp run without key frames (snapshots.json); rerun `vsgrasp grasp` without --no-clouds");
  return std::make_unique<DatasetViewSource>(what, o);
}

}  // namespace vsgrasp
