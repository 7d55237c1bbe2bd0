// vsgrasp-viewer: the view sources (a PCD, a grasp run folder) and
// screenshots rendered under Xvfb — not blank, and each overlay's colour
// where its geometry projects into the image.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/grasp/run_record.h"
#include "vsgrasp/viewer/scene_viewer.h"
#include "vsgrasp/viewer/view_frame.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

struct CommandResult {
  int code;
  std::string output;
};

CommandResult runOnce(const std::string& cmd) {
  CommandResult r{-1, ""};
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) r.output += buf;
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// As tests/grasp/cli/check.sh: when LeakSanitizer's own tracer crashed at the
// process's exit (a fault of the sanitizer runtime, not a leak report), the command
// runs again without the leak check, and says so; any other failure stands.
CommandResult run(const std::string& cmd) {
  CommandResult r = runOnce(cmd);
  if (r.code != 0 && r.output.find("Tracer caught signal") != std::string::npos &&
      r.output.find("LeakSanitizer has encountered a fatal error") != std::string::npos) {
    std::fprintf(stderr,
                 "LeakSanitizer's tracer crashed at exit (not a leak report); run again without the leak check\n");
    r = runOnce("ASAN_OPTIONS=\"${ASAN_OPTIONS:-}:detect_leaks=0\" " + cmd);
  }
  return r;
}

// ctest runs this binary under xvfb-run (one X server for all the tests).
bool haveDisplay() {
  const char* d = std::getenv("DISPLAY");
  return d && *d;
}

const std::string kViewer = VSGRASP_VIEWER_BIN;

// Gripper: fingers along +x, opening along y.
Eigen::Isometry3d gripperPose() {
  Eigen::Isometry3d T_bg = Eigen::Isometry3d::Identity();
  T_bg.linear().col(2) = -Eigen::Vector3d::UnitX();
  T_bg.linear().col(0) = Eigen::Vector3d::UnitY();
  T_bg.linear().col(1) = T_bg.linear().col(2).cross(T_bg.linear().col(0));
  T_bg.translation() = Eigen::Vector3d(0.35, -0.10, 0.15);
  return T_bg;
}

std::string poseText(const Eigen::Isometry3d& T) {
  std::string s = "[";
  for (int i = 0; i < 16; ++i) s += std::to_string(T.matrix()(i / 4, i % 4)) + (i < 15 ? "," : "]");
  return s;
}

class Viewer : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("vsgrasp_viewer_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir);
    frame = demoTableScene().render(defaultSyntheticIntrinsics(), demoCameraPose());
    frame.T_base_camera = demoCameraPose();
    frame.pose_known = true;
    pcd = (dir / "frame.pcd").string();
    writePcd(pcd, *frameToCloud(frame));
  }
  void TearDown() override { fs::remove_all(dir); }
  // Renders with --screenshot under Xvfb; empty Mat when it failed (the output is reported).
  cv::Mat screenshot(const std::string& source, const std::string& overlays, const std::string& extra = "") {
    const std::string png = (dir / ("shot_" + std::to_string(shots++) + ".png")).string();
    const CommandResult r = run(kViewer + " " + source + " --screenshot " + png + " --overlays " + overlays +
                                " --config-dir " VSGRASP_CONFIG_DIR " " + extra);
    EXPECT_EQ(r.code, 0) << r.output;
    return cv::imread(png, cv::IMREAD_COLOR);
  }
  static cv::Mat colour(const cv::Mat& img, const unsigned char rgb[3], int tol = 8) {
    cv::Mat m;
    cv::inRange(img, cv::Scalar(rgb[2] - tol, rgb[1] - tol, rgb[0] - tol),
                cv::Scalar(rgb[2] + tol, rgb[1] + tol, rgb[0] + tol), m);
    return m;
  }
  fs::path dir;
  RgbdFrame frame;
  std::string pcd;
  int shots = 0;
};

}  // namespace

TEST_F(Viewer, PcdSourceHasTheSegmentationOverlays) {
  auto src = openViewSource(pcd, {VSGRASP_CONFIG_DIR, "", 1});
  ASSERT_EQ(src->size(), 1u);
  const ViewFrame f = src->frame(0);
  EXPECT_EQ(f.cloud->width, 640u);
  EXPECT_TRUE(f.cloud->isOrganized());
  ASSERT_GE(f.rois.size(), 2u);
  ASSERT_EQ(f.roi_boxes.size(), f.rois.size());
  for (std::size_t i = 0; i < f.rois.size(); ++i) {
    // The box is centred on the ROI and as wide and tall as it.
    const OrientedBox& b = f.roi_boxes[i];
    EXPECT_LT((b.pose.translation() - f.rois[i].centroid.cast<double>()).norm(), 1e-6);
    EXPECT_NEAR(b.max.y() - b.min.y(), f.rois[i].height_m, 1e-6);
    EXPECT_NEAR(b.max.x() - b.min.x(), f.rois[i].width_m, 1e-6);
  }
  ASSERT_GE(f.images.size(), 6u);  // the segmentation figure's panels, in the paper's order
  EXPECT_EQ(f.images[0].first, "1_depth_image");
  EXPECT_EQ(f.images[5].first, "6_detected_rois");
  EXPECT_THROW(src->frame(1), Error);
}

TEST_F(Viewer, ScreenshotShowsEachRoiInItsColourWhereItIs) {
  if (!haveDisplay()) GTEST_SKIP() << "no X display: run under xvfb-run (ctest does)";
  const ViewFrame f = openViewSource(pcd, {VSGRASP_CONFIG_DIR, "", 1})->frame(0);
  const cv::Mat img = screenshot(pcd, "rois");
  ASSERT_FALSE(img.empty());
  ASSERT_EQ(img.cols, 640);
  ASSERT_EQ(img.rows, 480);
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, sd;
  cv::meanStdDev(grey, mean, sd);
  EXPECT_GT(sd[0], 20) << "blank screenshot";
  for (std::size_t i = 0; i < f.rois.size(); ++i) {
    const cv::Mat m = colour(img, OverlayColours::roi[i % 6]);
    const cv::Rect inner = f.rois[i].bbox;
    const cv::Rect outer = (inner - cv::Point(8, 8)) + cv::Size(16, 16);
    const int inside = cv::countNonZero(m(outer & cv::Rect(0, 0, 640, 480)));
    const int total = cv::countNonZero(m);
    EXPECT_GT(inside, f.rois[i].pixel_count / 2) << "ROI " << i;
    EXPECT_GT(inside, 0.9 * total) << "ROI " << i << ": its colour outside its box";
  }
  // Without the overlay the ROI colour is gone.
  const cv::Mat plain = screenshot(pcd, "none");
  ASSERT_FALSE(plain.empty());
  EXPECT_LT(cv::countNonZero(colour(plain, OverlayColours::roi[0], 2)), 20);
}

TEST_F(Viewer, MetricBoxesAndFrustumAreDrawn) {
  if (!haveDisplay()) GTEST_SKIP() << "no X display: run under xvfb-run (ctest does)";
  const ViewFrame f = openViewSource(pcd, {VSGRASP_CONFIG_DIR, "", 1})->frame(0);
  const cv::Mat img = screenshot(pcd, "boxes");
  ASSERT_FALSE(img.empty());
  const cv::Mat yellow = colour(img, OverlayColours::box, 40);
  ASSERT_GT(cv::countNonZero(yellow), 100);
  // Yellow only near the ROIs (their boxes are about their size).
  cv::Mat near = cv::Mat::zeros(img.size(), CV_8UC1);
  for (const Roi& r : f.rois) near(((r.bbox - cv::Point(30, 30)) + cv::Size(60, 60)) & cv::Rect(0, 0, 640, 480)) = 255;
  cv::Mat far;
  cv::bitwise_and(yellow, ~near, far);
  EXPECT_LT(cv::countNonZero(far), 0.05 * cv::countNonZero(yellow));
}

TEST_F(Viewer, GraspRunShowsFingerSpacesObjectAndGripper) {
  // A run folder as `vsgrasp grasp` writes it (format vsgrasp-run 1): one key frame with
  // the pose the finger spaces were placed at, and a run log with the estimates.
  const Eigen::Isometry3d T_bc = demoCameraPose();
  const Eigen::Vector3d object(0.55, 0.05, 0.115);  // E(F), base frame
  const Eigen::Isometry3d T_bg = gripperPose();
  const Eigen::Vector3d g = T_bg * Eigen::Vector3d(0, 0, -0.03);
  const PinholeIntrinsics& k = frame.intrinsics;
  RunMetadata meta;
  meta.object = "water_bottle";
  meta.config_dir = VSGRASP_CONFIG_DIR;
  RunRecordWriter record(meta);
  StepRecord step;
  step.time_s = 1.9, step.phase = Phase::Approach;
  step.object = object, step.object_reliable = true;
  step.gripper = g, step.gripper_cov = Eigen::Matrix3d::Identity() * 1e-4;
  record.addStep(step);
  step.time_s = 2.5, step.gripper = g + Eigen::Vector3d(0.05, 0, 0);  // after the key frame: on the path only
  record.addStep(step);
  Snapshot key;
  key.name = "gripper_detected", key.frame = frame, key.time_s = 2.0, key.T_base_gripper = T_bg, key.opening_m = 0.11;
  record.addSnapshot(key);
  cv::Mat panel(40, 60, CV_8UC1, cv::Scalar(128));
  record.addImage("gripper_finger1_d_filtered", panel);
  record.save(dir.string());
  auto src = openViewSource(dir.string(), {});
  ASSERT_EQ(src->size(), 1u);
  const ViewFrame f = src->frame(0);
  ASSERT_EQ(f.finger_spaces.size(), 2u);
  ASSERT_TRUE(f.object);
  ASSERT_TRUE(f.gripper);
  EXPECT_EQ(f.gripper_path.size(), 2u);
  EXPECT_NEAR(f.gripper->covariance.trace(), 3e-4, 1e-12);  // a rotation keeps the trace
  bool panel_shown = false;
  for (const auto& [name, img] : f.images)
    panel_shown |= name == "gripper_finger1_d_filtered" && img.type() == CV_8UC3 && img.cols == 60;
  EXPECT_TRUE(panel_shown);
  // The finger spaces sit where the paper's E_i put them: camera frame = T_cb * T_bg * E_i.
  const Eigen::Vector3d e1_centre = f.finger_spaces[0].pose * (0.5 * (f.finger_spaces[0].min + f.finger_spaces[0].max));
  const Eigen::Vector3d e1_base = T_bc * e1_centre;
  EXPECT_LT((T_bg.inverse() * e1_base).z(), 0);  // along -z_G: the fingers
  EXPECT_NEAR((T_bc * f.object->base).z(), object.z() - 0.23 / 2, 1e-6);
  EXPECT_LT((T_bc * f.gripper->position - g).norm(), 1e-6);

  if (!haveDisplay()) GTEST_SKIP() << "no X display: run under xvfb-run (ctest does)";
  auto projectedRect = [&](const OrientedBox& b) {
    std::vector<cv::Point2f> pts;
    for (const auto& c : b.corners()) {
      const Eigen::Vector2d uv = k.project(c);
      pts.emplace_back(float(uv.x()), float(uv.y()));
    }
    return cv::boundingRect(pts);
  };
  const cv::Mat img = screenshot(dir.string(), "fingers");
  ASSERT_FALSE(img.empty());
  const cv::Mat cyan = colour(img, OverlayColours::fingers, 40);
  const cv::Rect r =
      (projectedRect(f.finger_spaces[0]) | projectedRect(f.finger_spaces[1])) - cv::Point(4, 4) + cv::Size(8, 8);
  const int inside = cv::countNonZero(cyan(r & cv::Rect(0, 0, 640, 480)));
  EXPECT_GT(inside, 50);
  EXPECT_GT(inside, 0.9 * cv::countNonZero(cyan));
  const cv::Mat with_object = screenshot(dir.string(), "object");
  EXPECT_GT(cv::countNonZero(colour(with_object, OverlayColours::object, 60)), 200);
}

TEST_F(Viewer, UnversionedRunFolderIsRefusedWithAClearMessage) {
  // A run folder as vsgrasp wrote it before the format had a name and version:
  // snapshots.json beside the key frame and the run log, no run.json.
  writePcd((dir / "gripper_detected.pcd").string(), *frameToCloud(frame));
  const PinholeIntrinsics& k = frame.intrinsics;
  std::ofstream(dir / "snapshots.json")
      << "{\"object\":\"water_bottle\",\"method\":\"vgg\",\"config_dir\":\"" VSGRASP_CONFIG_DIR
         "\",\"snapshots\":[{\"name\":\"gripper_detected\",\"pcd\":\"gripper_detected.pcd\","
         "\"time_s\":2.0,\"T_base_camera\":"
      << poseText(demoCameraPose()) << ",\"T_base_gripper\":" << poseText(gripperPose())
      << ",\"opening_m\":0.11,\"intrinsics\":{\"fx\":" << k.fx << ",\"fy\":" << k.fy << ",\"cx\":" << k.cx
      << ",\"cy\":" << k.cy << ",\"width\":" << k.width << ",\"height\":" << k.height << "}}]}\n";
  std::ofstream(dir / "run_log.jsonl") << "{\"t\":1.9,\"phase\":\"approach\",\"object\":[0.55,0.05,0.115],"
                                          "\"object_reliable\":true}\n";
  std::string message;
  try {
    openViewSource(dir.string(), {});
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find((dir / "run.json").string() + ": missing"), std::string::npos) << message;
  EXPECT_NE(message.find("unversioned"), std::string::npos) << message;
  EXPECT_NE(message.find("vsgrasp-run version 1"), std::string::npos) << message;
  // The same from the command line: exit code 1 and the message, no screenshot.
  if (!haveDisplay()) GTEST_SKIP() << "no X display: run under xvfb-run (ctest does)";
  const CommandResult r = run(kViewer + " " + dir.string() + " --screenshot " + (dir / "x.png").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("unversioned"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "x.png"));
}

TEST_F(Viewer, RunWithoutKeyFramesSaysHowToGetThem) {
  RunMetadata meta;
  meta.object = "water_bottle";
  RunRecordWriter record(meta);
  record.addStep(StepRecord{});
  record.save(dir.string());
  try {
    openViewSource(dir.string(), {VSGRASP_CONFIG_DIR, "", 1});
    ADD_FAILURE() << "a run without key frames opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("without --no-clouds"), std::string::npos) << e.what();
  }
}

TEST_F(Viewer, BadInputGivesAClearErrorAndNoFile) {
  // No display at all: say so and suggest xvfb-run.
  CommandResult r = run("env -u DISPLAY " + kViewer + " " + pcd + " --screenshot " + (dir / "x.png").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("no display"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xvfb-run"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "x.png"));
  if (!haveDisplay()) GTEST_SKIP() << "no X display: run under xvfb-run (ctest does)";
  const std::string xv = kViewer + " ";
  r = run(xv + (dir / "nowhere.pcd").string() + " --screenshot " + (dir / "x.png").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("nowhere.pcd"), std::string::npos) << r.output;
  // An unorganised cloud.
  pcl::PointCloud<pcl::PointXYZRGBA> flat;
  flat.resize(100);
  for (auto& p : flat) p.x = p.y = 0, p.z = 1;
  flat.width = 100, flat.height = 1;
  writePcd((dir / "flat.pcd").string(), flat);
  r = run(xv + (dir / "flat.pcd").string() + " --screenshot " + (dir / "x.png").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("flat.pcd"), std::string::npos) << r.output;
  // A truncated file.
  std::ifstream in(pcd, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir / "cut.pcd", std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  r = run(xv + (dir / "cut.pcd").string() + " --screenshot " + (dir / "x.png").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("cut.pcd"), std::string::npos) << r.output;
  r = run(xv + pcd + " --overlays rois,teapots --screenshot " + (dir / "x.png").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("teapots"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "x.png"));
}
