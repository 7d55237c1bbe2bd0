// The grasp run folder (run_record.h): a hand-made record survives save and
// load unchanged; other format names and versions, unversioned old folders,
// missing and corrupt files are refused naming the file; a failed save leaves
// nothing behind; run.mcap (run_mcap.h) reads back as Foxglove would see it.
// No simulator: this links vsgrasp_grasp (and vsgrasp_rosbag2 to read the MCAP).
#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <variant>
#include <vector>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/grasp/run_mcap.h"
#include "vsgrasp/grasp/run_record.h"
#include "vsgrasp/rosbag2/mcap.h"
#include "vsgrasp/version.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const fs::path kFixture = fs::path(VSGRASP_TEST_SOURCE_DIR) / "grasp/data/run_v1";

Eigen::Isometry3d pose(double yaw, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d(0.2, -0.3, 0.9).normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

// A 4x3 organised frame: a slanted plane with two missing pixels, every pixel its own colour.
RgbdFrame smallFrame(double stamp_s) {
  RgbdFrame f;
  f.intrinsics.width = 4, f.intrinsics.height = 3;
  f.intrinsics.fx = 5.25, f.intrinsics.fy = 5.5, f.intrinsics.cx = 1.5, f.intrinsics.cy = 1.0;
  f.intrinsics.distortion = {0.01, -0.002, 0, 0, 0.0001};
  f.depth = cv::Mat(3, 4, CV_32FC1);
  f.color = cv::Mat(3, 4, CV_8UC3);
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 4; ++u) {
      f.depth.at<float>(v, u) = 0.8f + 0.0137f * float(u) + 0.021f * float(v);
      f.color.at<cv::Vec3b>(v, u) = cv::Vec3b(uchar(20 * u + v), uchar(200 - 30 * v), uchar(7 * u * v + 1));
    }
  f.depth.at<float>(0, 3) = std::numeric_limits<float>::quiet_NaN();
  f.depth.at<float>(2, 0) = std::numeric_limits<float>::quiet_NaN();
  f.stamp_s = stamp_s;
  f.T_base_camera = pose(0.7, {0.1, -0.45, 0.62});
  f.pose_known = true;
  f.frame_id = "head_camera_optical";
  return f;
}

StepRecord step(double t, Phase p) {
  StepRecord s;
  s.time_s = t;
  s.phase = p;
  s.commanded = {0.3 + t / 100, -0.1, 0.2};
  s.perception_ms = 6.5 + t;
  s.detections = int(t * 3);
  return s;
}

// Deterministic: the frozen fixture tests/grasp/data/run_v1 was saved from it.
RunRecord handMadeRecord() {
  RunRecord r;
  r.metadata.object = "water_bottle";
  r.metadata.method = GraspMethod::NVGG;
  r.metadata.seed = 12345678901234ull;
  r.metadata.model_error_mm = 40;
  r.metadata.world = "paper", r.metadata.profile = "paper", r.metadata.distractors = {"mug", "soda_can"};
  r.metadata.config_dir = "/opt/vsgrasp/configs";
  r.metadata.vsgrasp_version = "0.0-test";
  RunSummary& s = r.summary;
  s.outcome = Outcome::ObjectNotTouched;
  s.error = "";
  s.time_s = 12.345678901234567, s.detect_time_s = 0.4;
  s.final_error_mm = 3.0000000000000004, s.true_final_error_mm = 5.25;
  s.object_truth_m = {0.55, 0.0512, 0.0};
  s.model_error_vector_m = {0.021, -0.03, 0.017};
  s.corrections = 5, s.waits = 2, s.unreachable_corrections = 1;
  s.first_touch = "left_finger at 11.2 s";
  s.wall_s = 7.5, s.perception_ms_median = 6.84;
  r.steps.push_back(step(0.0, Phase::Detect));  // nothing seen
  StepRecord a = step(1.9, Phase::Approach);
  a.object = Eigen::Vector3d(0.55, 0.05, 0.115);
  a.object_q = 0.0123, a.object_reliable = true;
  a.gripper = Eigen::Vector3d(0.35, -0.1, 0.15);
  a.gripper_cov << 1e-4, 2e-6, -3e-6, 2.5e-6, 4e-4, 1e-7, -3e-6, 1e-7, 9e-4;  // not quite symmetric: kept as is
  a.fingers_seen = 2;
  a.target = Eigen::Vector3d(0.5, 0.02, 0.1);
  a.estimated = Eigen::Vector3d(0.36, -0.11, 0.14);
  a.true_gripper = Eigen::Vector3d(0.37, -0.09, 0.16);
  a.true_object = Eigen::Vector3d(0.52, 0.03, -0.05);
  a.waiting = true;
  r.steps.push_back(a);
  StepRecord b = step(2.1, Phase::Close);
  b.gripper_failure = "finger 2: no dark superpixel";
  b.object_q = kNaN;  // not finite: null in the file, NaN again
  r.steps.push_back(b);
  cv::Mat bgr(5, 6, CV_8UC3), grey(4, 3, CV_8UC1), deep(2, 3, CV_16UC1);
  cv::RNG rng(15);  // its own generator: the same pixels on every call
  rng.fill(bgr, cv::RNG::UNIFORM, 0, 256), rng.fill(grey, cv::RNG::UNIFORM, 0, 256);
  rng.fill(deep, cv::RNG::UNIFORM, 0, 65536);
  r.images = {{"gripper_finger1_a_projection", bgr}, {"mask", grey}, {"depth_mm", deep}};
  Snapshot k;
  k.name = "object_detected", k.frame = smallFrame(0.4), k.time_s = 0.4;
  r.snapshots.push_back(k);
  k.name = "gripper_detected", k.frame = smallFrame(1.9), k.time_s = 1.9;
  k.frame.T_base_camera = pose(0.8, {0.1, -0.45, 0.62});
  k.T_base_gripper = pose(-1.2, {0.35, -0.1, 0.15}), k.opening_m = 0.11;
  r.snapshots.push_back(k);
  return r;
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

::testing::AssertionResult sameMat(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size())
    return ::testing::AssertionFailure() << "type/size " << a.type() << " " << a.size() << " vs " << b.type() << " "
                                         << b.size();
  for (int v = 0; v < a.rows; ++v)
    for (std::size_t i = 0; i < a.cols * a.elemSize(); ++i) {
      const uchar* pa = a.ptr<uchar>(v) + i;
      const uchar* pb = b.ptr<uchar>(v) + i;
      if (a.depth() == CV_32F && i % 4 == 0) {
        float fa, fb;
        std::memcpy(&fa, pa, 4), std::memcpy(&fb, pb, 4);
        if (!same(fa, fb)) return ::testing::AssertionFailure() << "float at row " << v << " byte " << i;
        i += 3;
      } else if (*pa != *pb) {
        return ::testing::AssertionFailure() << "byte at row " << v << " byte " << i;
      }
    }
  return ::testing::AssertionSuccess();
}

template <class M>
bool sameMatrix(const M& a, const M& b) {
  for (int i = 0; i < a.size(); ++i)
    if (!same(a.data()[i], b.data()[i])) return false;
  return true;
}

void expectSameStep(const StepRecord& a, const StepRecord& b, std::size_t i) {
  SCOPED_TRACE("step " + std::to_string(i));
  EXPECT_TRUE(same(a.time_s, b.time_s));
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_TRUE(same(a.pan_tilt_rad.x(), b.pan_tilt_rad.x()) && same(a.pan_tilt_rad.y(), b.pan_tilt_rad.y()));
  ASSERT_EQ(bool(a.object), bool(b.object));
  if (a.object) {
    EXPECT_TRUE(sameMatrix(*a.object, *b.object));
  }
  EXPECT_TRUE(same(a.object_q, b.object_q)) << a.object_q << " vs " << b.object_q;
  EXPECT_EQ(a.object_reliable, b.object_reliable);
  EXPECT_EQ(a.detections, b.detections);
  ASSERT_EQ(bool(a.gripper), bool(b.gripper));
  if (a.gripper) {
    EXPECT_TRUE(sameMatrix(*a.gripper, *b.gripper));
  }
  EXPECT_TRUE(sameMatrix(a.gripper_cov, b.gripper_cov)) << a.gripper_cov << "\nvs\n" << b.gripper_cov;
  EXPECT_EQ(a.fingers_seen, b.fingers_seen);
  EXPECT_EQ(a.gripper_failure, b.gripper_failure);
  EXPECT_TRUE(sameMatrix(a.commanded, b.commanded));
  EXPECT_TRUE(sameMatrix(a.estimated, b.estimated));
  for (const auto& [x, y] : {std::pair{&a.true_gripper, &b.true_gripper}, std::pair{&a.true_object, &b.true_object}}) {
    ASSERT_EQ(bool(*x), bool(*y));
    if (*x) {
      EXPECT_TRUE(sameMatrix(**x, **y));
    }
  }
  ASSERT_EQ(bool(a.target), bool(b.target));
  if (a.target) {
    EXPECT_TRUE(sameMatrix(*a.target, *b.target));
  }
  EXPECT_EQ(a.waiting, b.waiting);
  EXPECT_TRUE(same(a.perception_ms, b.perception_ms));
}

void expectSameSnapshot(const Snapshot& a, const Snapshot& b) {
  SCOPED_TRACE("snapshot " + a.name);
  EXPECT_EQ(a.name, b.name);
  EXPECT_TRUE(same(a.time_s, b.time_s));
  EXPECT_TRUE(same(a.opening_m, b.opening_m));
  ASSERT_EQ(bool(a.T_base_gripper), bool(b.T_base_gripper));
  if (a.T_base_gripper) {
    EXPECT_TRUE(sameMatrix(a.T_base_gripper->matrix(), b.T_base_gripper->matrix()));
  }
  const RgbdFrame &fa = a.frame, &fb = b.frame;
  EXPECT_TRUE(sameMat(fa.color, fb.color));
  EXPECT_TRUE(sameMat(fa.depth, fb.depth));
  EXPECT_TRUE(same(fa.stamp_s, fb.stamp_s));
  EXPECT_TRUE(sameMatrix(fa.T_base_camera.matrix(), fb.T_base_camera.matrix()));
  EXPECT_EQ(fa.pose_known, fb.pose_known);
  EXPECT_EQ(fa.frame_id, fb.frame_id);
  const PinholeIntrinsics &ka = fa.intrinsics, &kb = fb.intrinsics;
  EXPECT_EQ(ka.width, kb.width);
  EXPECT_EQ(ka.height, kb.height);
  EXPECT_TRUE(same(ka.fx, kb.fx) && same(ka.fy, kb.fy) && same(ka.cx, kb.cx) && same(ka.cy, kb.cy));
  EXPECT_EQ(ka.distortion_model, kb.distortion_model);
  EXPECT_EQ(ka.distortion, kb.distortion);
}

void expectSameRecord(const RunRecord& a, const RunRecord& b, bool same_version = true) {
  EXPECT_EQ(a.metadata.object, b.metadata.object);
  EXPECT_EQ(a.metadata.method, b.metadata.method);
  EXPECT_EQ(a.metadata.seed, b.metadata.seed);
  EXPECT_TRUE(same(a.metadata.model_error_mm, b.metadata.model_error_mm));
  EXPECT_EQ(a.metadata.world, b.metadata.world);
  EXPECT_EQ(a.metadata.profile, b.metadata.profile);
  EXPECT_EQ(a.metadata.distractors, b.metadata.distractors);
  EXPECT_EQ(a.metadata.config_dir, b.metadata.config_dir);
  if (same_version) {
    EXPECT_EQ(a.metadata.vsgrasp_version, b.metadata.vsgrasp_version);
  }
  const RunSummary &sa = a.summary, &sb = b.summary;
  EXPECT_EQ(sa.outcome, sb.outcome);
  EXPECT_EQ(sa.error, sb.error);
  EXPECT_TRUE(same(sa.time_s, sb.time_s) && same(sa.detect_time_s, sb.detect_time_s));
  EXPECT_TRUE(same(sa.final_error_mm, sb.final_error_mm) && same(sa.true_final_error_mm, sb.true_final_error_mm));
  EXPECT_TRUE(sameMatrix(sa.object_truth_m, sb.object_truth_m));
  EXPECT_TRUE(sameMatrix(sa.model_error_vector_m, sb.model_error_vector_m));
  EXPECT_EQ(sa.corrections, sb.corrections);
  EXPECT_EQ(sa.waits, sb.waits);
  EXPECT_EQ(sa.unreachable_corrections, sb.unreachable_corrections);
  EXPECT_EQ(sa.first_touch, sb.first_touch);
  EXPECT_TRUE(same(sa.wall_s, sb.wall_s) && same(sa.perception_ms_median, sb.perception_ms_median));
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) expectSameStep(a.steps[i], b.steps[i], i);
  ASSERT_EQ(a.images.size(), b.images.size());
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_EQ(a.images[i].first, b.images[i].first);
    EXPECT_TRUE(sameMat(a.images[i].second, b.images[i].second)) << a.images[i].first;
  }
  ASSERT_EQ(a.snapshots.size(), b.snapshots.size());
  for (std::size_t i = 0; i < a.snapshots.size(); ++i) expectSameSnapshot(a.snapshots[i], b.snapshots[i]);
}

using vsgrasp::test::errorOf;

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}
void writeJson(const fs::path& p, const nlohmann::json& j) { std::ofstream(p) << j.dump(2); }

class RunRecordTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root = fs::temp_directory_path() / ("vsgrasp_run_record_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root);
    fs::create_directories(root);
    run = root / "run";
  }
  void TearDown() override { fs::remove_all(root); }
  bool temporariesLeft() const {
    for (const auto& e : fs::directory_iterator(root))
      if (e.path().filename().string().rfind(".", 0) == 0) return true;
    return false;
  }
  fs::path root, run;
};

}  // namespace

TEST_F(RunRecordTest, HandMadeRecordSurvivesSaveAndLoad) {
  RunRecord r = handMadeRecord();
  // Not in the frozen fixture (added within version 1; an older log reads as zero).
  for (std::size_t i = 0; i < r.steps.size(); ++i) r.steps[i].pan_tilt_rad = {-0.67 + 0.01 * double(i), 0.68};
  saveRunRecord(r, run.string());
  const nlohmann::json m = readJson(run / "run.json");
  EXPECT_EQ(m["format"], "vsgrasp-run");
  EXPECT_EQ(m["format_version"], 1);
  EXPECT_EQ(m["snapshots"].size(), 2u);
  for (const char* f : {"result.json", "run_log.jsonl", "object_detected.pcd", "gripper_detected.pcd", "mask.png"})
    EXPECT_TRUE(fs::exists(run / f)) << f;
  EXPECT_FALSE(temporariesLeft());
  expectSameRecord(r, loadRunRecord(run.string()));
  // What `vsgrasp trials` reads: the summary alone.
  const RunRecord summary = loadRunRecord(run.string(), {false, false, false});
  EXPECT_TRUE(summary.steps.empty() && summary.images.empty() && summary.snapshots.empty());
  EXPECT_EQ(summary.summary.corrections, 5);
}

TEST_F(RunRecordTest, WriterCopiesWhatItCollectsAndChecksNames) {
  RunMetadata meta;
  meta.object = "mug";
  RunRecordWriter w(meta);
  EXPECT_EQ(w.record().metadata.vsgrasp_version, VSGRASP_VERSION);
  cv::Mat img(2, 2, CV_8UC1, cv::Scalar(7));
  w.addImage("panel", img);
  img.setTo(99);  // the caller reuses its buffer
  Snapshot s;
  s.name = "object_detected", s.frame = smallFrame(1);
  w.addSnapshot(s);
  s.frame.depth.setTo(5);
  w.addStep(step(0.5, Phase::Lift));
  EXPECT_EQ(w.record().images[0].second.at<uchar>(0, 0), 7);
  EXPECT_NEAR(w.record().snapshots[0].frame.depth.at<float>(0, 0), 0.8f, 1e-6);
  // A hand-made record with two images of one name is refused at save.
  RunRecord twice = w.record();
  twice.images.push_back(twice.images[0]);
  EXPECT_NE(errorOf([&] { saveRunRecord(twice, run.string()); }).find("two images named 'panel'"), std::string::npos);
  EXPECT_FALSE(fs::exists(run));
  w.addImage("panel", img);  // the later one of a name wins, as the file would
  ASSERT_EQ(w.record().images.size(), 1u);
  EXPECT_EQ(w.record().images[0].second.at<uchar>(0, 0), 99);
  EXPECT_NE(errorOf([&] { w.addImage("../escape", img); }).find("'../escape' cannot be a file name"),
            std::string::npos);
  s.name = "";
  EXPECT_NE(errorOf([&] { w.addSnapshot(s); }).find("snapshot name ''"), std::string::npos);
  w.save(run.string());
  const RunRecord back = loadRunRecord(run.string());
  expectSameRecord(w.record(), back);
  EXPECT_EQ(back.metadata.vsgrasp_version, VSGRASP_VERSION);
}

TEST_F(RunRecordTest, SavingIntoAnExistingFolderReplacesThePreviousRun) {
  // A trial's folder: output.txt (the child's stdout) is there before the record.
  fs::create_directories(run);
  std::ofstream(run / "output.txt") << "progress\n";
  std::ofstream(run / "snapshots.json") << "{}";  // left by an unversioned run
  RunRecord first = handMadeRecord();
  saveRunRecord(first, run.string());
  RunRecord second = handMadeRecord();
  second.images.resize(1);
  second.snapshots.clear();
  second.summary.outcome = Outcome::GripperLost;
  saveRunRecord(second, run.string());
  expectSameRecord(second, loadRunRecord(run.string()));
  EXPECT_TRUE(fs::exists(run / "output.txt"));
  EXPECT_FALSE(fs::exists(run / "mask.png"));  // the first run's files that the second did not write
  EXPECT_FALSE(fs::exists(run / "object_detected.pcd"));
  EXPECT_FALSE(fs::exists(run / "snapshots.json"));
  EXPECT_FALSE(temporariesLeft());
}

TEST_F(RunRecordTest, OtherVersionsAndFormatsAreRefusedNamingFileAndVersions) {
  saveRunRecord(handMadeRecord(), run.string());
  const fs::path manifest = run / "run.json";
  const std::string file = manifest.string();
  nlohmann::json m = readJson(manifest);
  for (int version : {0, 99}) {
    m["format_version"] = version;
    writeJson(manifest, m);
    const std::string e = errorOf([&] { loadRunRecord(run.string()); });
    SCOPED_TRACE(e);
    EXPECT_NE(e.find(file), std::string::npos);
    EXPECT_NE(e.find("format version " + std::to_string(version)), std::string::npos);
    EXPECT_NE(e.find("supported version 1"), std::string::npos);
    EXPECT_NE(e.find(version > 1 ? "newer" : "older"), std::string::npos);
  }
  m["format_version"] = "1";
  writeJson(manifest, m);
  EXPECT_NE(errorOf([&] { loadRunRecord(run.string()); }).find("format_version missing or not an integer"),
            std::string::npos);
  m["format_version"] = 1;
  m["format"] = "vsgrasp-campaign";
  writeJson(manifest, m);
  std::string e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find(file), std::string::npos) << e;
  EXPECT_NE(e.find("vsgrasp-campaign"), std::string::npos) << e;
  EXPECT_NE(e.find("expected \"vsgrasp-run\""), std::string::npos) << e;
  m.erase("format");
  writeJson(manifest, m);
  EXPECT_NE(errorOf([&] { loadRunRecord(run.string()); }).find("format missing"), std::string::npos);
  std::ofstream(manifest) << "{\"format\": \"vsgrasp-run\", \"format_vers";
  e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find(file + ": not valid JSON"), std::string::npos) << e;
}

TEST_F(RunRecordTest, UnversionedFolderOfAnOlderVsgraspIsRefused) {
  // What `vsgrasp grasp` wrote before the format had a name: no run.json.
  fs::create_directories(run);
  std::ofstream(run / "result.json") << "{\"outcome\":\"object touched\"}";
  std::ofstream(run / "run_log.jsonl") << "{\"t\":0,\"phase\":\"detect\"}\n";
  std::ofstream(run / "snapshots.json") << "{\"snapshots\":[]}";
  EXPECT_TRUE(looksLikeRunFolder(run.string()));
  const std::string e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find((run / "run.json").string() + ": missing"), std::string::npos) << e;
  EXPECT_NE(e.find("unversioned"), std::string::npos) << e;
  EXPECT_NE(e.find("vsgrasp-run version 1"), std::string::npos) << e;
  // A folder that is no run at all is told apart.
  EXPECT_FALSE(looksLikeRunFolder(root.string() + "/nowhere"));
  fs::create_directories(root / "empty");
  EXPECT_FALSE(looksLikeRunFolder((root / "empty").string()));
  EXPECT_NE(errorOf([&] { loadRunRecord((root / "empty").string()); }).find("not a grasp run folder"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { loadRunRecord((root / "nowhere").string()); }).find("nowhere: no such run folder"),
            std::string::npos);
}

TEST_F(RunRecordTest, MissingAndCorruptFilesAreNamed) {
  saveRunRecord(handMadeRecord(), run.string());
  const fs::path pcd = run / "gripper_detected.pcd";
  std::ifstream in(pcd, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  in.close();
  std::ofstream(pcd, std::ios::binary) << bytes.substr(0, bytes.size() - 40);
  std::string e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find(pcd.string()), std::string::npos) << e;
  // The summary alone does not touch the key frames.
  EXPECT_NO_THROW(loadRunRecord(run.string(), {true, true, false}));
  std::ofstream(pcd, std::ios::binary) << bytes;
  EXPECT_NO_THROW(loadRunRecord(run.string()));

  fs::remove(run / "mask.png");
  e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find((run / "mask.png").string()), std::string::npos) << e;
  saveRunRecord(handMadeRecord(), run.string());

  const fs::path log = run / "run_log.jsonl";
  std::ifstream lin(log);
  const std::string lines((std::istreambuf_iterator<char>(lin)), {});
  lin.close();
  std::ofstream(log) << lines.substr(0, lines.find('\n') + 20);  // line 2 cut short
  e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find(log.string() + ":2"), std::string::npos) << e;
  std::ofstream(log) << lines.substr(0, lines.rfind('\n', lines.size() - 2) + 1);  // the last line gone
  e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find(log.string() + ": 2 steps, " + (run / "run.json").string() + " says 3"), std::string::npos) << e;
  std::ofstream(log) << "{\"t\":1,\"phase\":\"hover\"}\n";
  e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find(log.string() + ":1: field 'phase': unknown phase 'hover'"), std::string::npos) << e;
  fs::remove(log);
  e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find(log.string() + ": missing"), std::string::npos) << e;

  fs::remove(run / "result.json");
  e = errorOf([&] { loadRunRecord(run.string(), {false, false, false}); });
  EXPECT_NE(e.find((run / "result.json").string() + ": missing"), std::string::npos) << e;
  // A manifest that points outside the folder.
  saveRunRecord(handMadeRecord(), run.string());
  nlohmann::json m = readJson(run / "run.json");
  m["result"] = "../elsewhere.json";
  writeJson(run / "run.json", m);
  e = errorOf([&] { loadRunRecord(run.string()); });
  EXPECT_NE(e.find("field 'result': '../elsewhere.json' is not a file name in the run folder"), std::string::npos) << e;
}

TEST_F(RunRecordTest, FailedSaveLeavesNoPartialFolder) {
  // The folder cannot be made: its parent is a file.
  std::ofstream(root / "plain_file") << "x";
  const std::string blocked = (root / "plain_file" / "run").string();
  std::string e = errorOf([&] { saveRunRecord(handMadeRecord(), blocked); });
  EXPECT_NE(e.find(blocked + ": cannot save the run record"), std::string::npos) << e;
  EXPECT_NE(errorOf([&] { checkRunFolderWritable(blocked); }).find(blocked), std::string::npos);
  // A failure half-way: the run log and images are written, then a key frame is inconsistent.
  RunRecord bad = handMadeRecord();
  bad.snapshots[1].frame.intrinsics.width = 5;
  e = errorOf([&] { saveRunRecord(bad, run.string()); });
  EXPECT_NE(e.find(run.string() + ": cannot save the run record"), std::string::npos) << e;
  EXPECT_NE(e.find("gripper_detected"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(run));
  EXPECT_FALSE(temporariesLeft());
  // Over an existing run, the same failure leaves that run as it was.
  const RunRecord good = handMadeRecord();
  saveRunRecord(good, run.string());
  EXPECT_THROW(saveRunRecord(bad, run.string()), Error);
  expectSameRecord(good, loadRunRecord(run.string()));
  EXPECT_FALSE(temporariesLeft());
}

TEST_F(RunRecordTest, FrozenVersion1FolderStillReads) {
  // Saved once from handMadeRecord() by this build's writer: a change of the
  // writer that this reader cannot follow must bump kRunFormatVersion.
  // VSGRASP_WRITE_RUN_FIXTURE=DIR writes it (for a new version's fixture).
  if (const char* out = std::getenv("VSGRASP_WRITE_RUN_FIXTURE")) saveRunRecord(handMadeRecord(), out);
  if (!fs::exists(kFixture / "run.json")) FAIL() << kFixture << ": the fixture is missing";
  // Fields added within version 1 after the fixture was saved read as absent (estimated: zero).
  RunRecord expected = handMadeRecord();
  for (StepRecord& s : expected.steps) s.estimated.setZero(), s.true_gripper.reset(), s.true_object.reset();
  expected.metadata.world = "harsh", expected.metadata.profile = "vsgrasp", expected.metadata.distractors.clear();
  expectSameRecord(expected, loadRunRecord(kFixture.string()), false);
}

// Found by fuzzing (issue 18, tests/fuzz/regressions/run/): a "seed" of 1.23e62 went
// through nlohmann's get<uint64_t>(), a float-to-integer conversion out of range
// (undefined behaviour); integers of the wrong size were cut without a word.
TEST_F(RunRecordTest, IntegersOutOfRangeOrNotWholeAreNamed) {
  saveRunRecord(handMadeRecord(), run.string());
  const fs::path manifest = run / "run.json";
  std::ifstream in(manifest);
  const nlohmann::json good = nlohmann::json::parse(in);
  in.close();
  auto refusal = [&](const char* key, const nlohmann::json& v) {
    nlohmann::json m = good;
    m[key] = v;
    std::ofstream(manifest) << m.dump();
    return errorOf([&] { loadRunRecord(run.string()); });
  };
  std::string e = refusal("seed", 1.23456e62);
  EXPECT_NE(e.find("field 'seed': must be a whole number"), std::string::npos) << e;
  EXPECT_NE(e.find(manifest.string()), std::string::npos) << e;
  e = refusal("seed", -1);
  EXPECT_NE(e.find("field 'seed': -1 is out of range"), std::string::npos) << e;
  e = refusal("run_log_steps", 4294967296.5);
  EXPECT_NE(e.find("field 'run_log_steps': must be a whole number"), std::string::npos) << e;
  std::ofstream(manifest) << good.dump();
  EXPECT_NO_THROW(loadRunRecord(run.string()));
}

// Fault injection's fields (added within version 1): they survive save and load; a folder
// from before them reads as a run without faults, its steps' frames all valid.
TEST_F(RunRecordTest, FaultFieldsSurviveSaveAndLoadAndOlderRecordsReadAsNone) {
  RunRecord r = handMadeRecord();
  r.metadata.faults = "drop=0.3:0,arm_late=0.2:0.5";
  RunSummary& s = r.summary;
  s.outcome = Outcome::WatchdogStop;
  s.error = "watchdog: no valid frame for 0.5 s";
  s.workspace_violations = 2, s.invalid_frames = 17, s.watchdog_s = 0.5;
  s.last_valid_frame_s = 1.2, s.watchdog_stop_s = 1.734;
  s.faults_injected = {{"frames", 60}, {"dropped", 17}, {"arm_late", 1}};
  r.steps[1].workspace_refusals = 1;
  r.steps[2].frame_fault = "dropped", r.steps[2].last_valid_frame_s = 1.9, r.steps[2].watchdog_stop = true;
  saveRunRecord(r, run.string());
  const RunRecord back = loadRunRecord(run.string());
  expectSameRecord(r, back);
  EXPECT_EQ(back.metadata.faults, r.metadata.faults);
  EXPECT_EQ(back.summary.outcome, Outcome::WatchdogStop);
  EXPECT_EQ(back.summary.workspace_violations, 2);
  EXPECT_EQ(back.summary.invalid_frames, 17);
  EXPECT_EQ(back.summary.watchdog_s, 0.5);
  EXPECT_EQ(back.summary.last_valid_frame_s, 1.2);
  EXPECT_EQ(back.summary.watchdog_stop_s, 1.734);
  EXPECT_EQ(back.summary.faults_injected, s.faults_injected);
  EXPECT_EQ(back.steps[0].last_valid_frame_s, back.steps[0].time_s) << "a valid frame's step: its own time";
  EXPECT_EQ(back.steps[1].workspace_refusals, 1);
  EXPECT_TRUE(back.steps[1].frame_fault.empty());
  EXPECT_FALSE(back.steps[1].watchdog_stop);
  EXPECT_EQ(back.steps[2].frame_fault, "dropped");
  EXPECT_EQ(back.steps[2].last_valid_frame_s, 1.9);
  EXPECT_TRUE(back.steps[2].watchdog_stop);
  const nlohmann::json result = readJson(run / "result.json");
  EXPECT_EQ(result["outcome"], "stopped by watchdog");
  EXPECT_EQ(result["faults"], r.metadata.faults);
  EXPECT_EQ(result["watchdog"]["stop_s"], 1.734);

  // A count that is not a whole number, or counts that are not an object, are named.
  nlohmann::json bad = result;
  bad["faults_injected"]["dropped"] = 1.5;
  writeJson(run / "result.json", bad);
  EXPECT_NE(errorOf([&] { loadRunRecord(run.string()); }).find("faults_injected"), std::string::npos);
  bad["faults_injected"] = "many";
  writeJson(run / "result.json", bad);
  EXPECT_NE(errorOf([&] { loadRunRecord(run.string()); }).find("faults_injected"), std::string::npos);

  const RunRecord old = loadRunRecord(kFixture.string());
  EXPECT_EQ(old.metadata.faults, "");
  EXPECT_EQ(old.summary.workspace_violations, 0);
  EXPECT_EQ(old.summary.invalid_frames, 0);
  EXPECT_EQ(old.summary.watchdog_s, -1);
  EXPECT_TRUE(old.summary.faults_injected.empty());
  for (const StepRecord& st : old.steps) {
    EXPECT_TRUE(st.frame_fault.empty());
    EXPECT_EQ(st.last_valid_frame_s, st.time_s);
    EXPECT_FALSE(st.watchdog_stop);
  }
}

// ---- run.mcap (run_mcap.h) -------------------------------------------------

namespace {

std::vector<std::uint8_t> fromBase64(const std::string& s) {
  const std::string k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t bits = 0;
  int n = 0;
  for (char c : s) {
    if (c == '=') break;
    const std::size_t v = k.find(c);
    if (v == std::string::npos) throw Error(std::string("base64: bad character '") + c + "'");
    bits = bits << 6 | std::uint32_t(v), n += 6;
    if (n >= 8) out.push_back(std::uint8_t(bits >> (n -= 8)));
  }
  return out;
}

// Whether `v` has what `schema` (the subset of JSON Schema run.mcap's schemas use) asks for.
::testing::AssertionResult matches(const nlohmann::json& schema, const nlohmann::json& v, const std::string& where) {
  auto fail = [&](const std::string& why) { return ::testing::AssertionFailure() << where << ": " << why; };
  if (schema.contains("oneOf")) {
    for (const auto& option : schema["oneOf"])
      if (option["const"] == v) return ::testing::AssertionSuccess();
    return fail("not one of the enumeration's values: " + v.dump());
  }
  const std::string type = schema.value("type", "");
  if (type == "object") {
    if (!v.is_object()) return fail("not an object");
    for (const auto& key : schema["required"])
      if (!v.contains(key.get<std::string>())) return fail("missing " + key.dump());
    for (const auto& [key, value] : v.items())
      if (schema["properties"].contains(key))
        if (auto r = matches(schema["properties"][key], value, where + "." + key); !r) return r;
  } else if (type == "array") {
    if (!v.is_array()) return fail("not an array");
    for (std::size_t i = 0; i < v.size(); ++i)
      if (auto r = matches(schema["items"], v[i], where + "[" + std::to_string(i) + "]"); !r) return r;
  } else if ((type == "number" && !v.is_number()) || (type == "integer" && !v.is_number_integer()) ||
             (type == "string" && !v.is_string()) || (type == "boolean" && !v.is_boolean())) {
    return fail("not a " + type + ": " + v.dump());
  }
  return ::testing::AssertionSuccess();
}

Eigen::Vector3d position(const nlohmann::json& primitive) {
  const nlohmann::json& p = primitive["pose"]["position"];
  return {p["x"].get<double>(), p["y"].get<double>(), p["z"].get<double>()};
}

// A run.mcap read back: each message's JSON by topic, in log-time order.
struct McapContents {
  std::map<std::string, std::string> schema_of, encoding_of;  // by topic
  std::map<std::string, nlohmann::json> schemas;              // by schema name
  std::map<std::string, std::vector<nlohmann::json>> messages;
  std::map<std::string, std::vector<std::uint64_t>> log_times;
};

McapContents readMcap(mcap::McapReader& reader) {
  McapContents c;
  for (const auto& [id, ch] : reader.channels()) {
    const mcap::Schema& s = reader.schemas().at(ch.schema_id);
    c.schema_of[ch.topic] = s.name, c.encoding_of[ch.topic] = s.encoding + "/" + ch.message_encoding;
    c.schemas[s.name] = nlohmann::json::parse(s.data.begin(), s.data.end());
  }
  for (const mcap::MessageRef& ref : reader.messages()) {
    const mcap::MessageView m = reader.read(ref);
    const std::string& topic = reader.channels().at(m.channel_id).topic;
    c.messages[topic].push_back(nlohmann::json::parse(m.data, m.data + m.size));
    c.log_times[topic].push_back(m.log_time);
  }
  return c;
}

// The entity `id` of the /scene update at `t_s` that has it.
const nlohmann::json* sceneEntity(const McapContents& c, double t_s, const std::string& id) {
  const auto& scene = c.messages.at("/scene");
  for (std::size_t i = 0; i < scene.size(); ++i)
    if (c.log_times.at("/scene")[i] == std::uint64_t(std::llround(t_s * 1e9)))
      for (const auto& e : scene[i]["entities"])
        if (e["id"] == id) return &e;
  return nullptr;
}

RunMcapGeometry paperGeometry() {
  RunMcapGeometry g;
  g.object = ObjectSpec{"water_bottle", 0.07, 0.23, 0.4, ""};
  g.gripper = GripperGeometry{0.13, 0.02, 0.015, 0.06, 0.11, 0.04};
  return g;
}

RunRecord recordWithRois() {
  RunRecord r = handMadeRecord();
  RoiInBase roi;
  roi.centroid = {0.54, 0.06, 0.1}, roi.axis = Eigen::Vector3d(0.1, 0, 1).normalized();
  roi.width_m = 0.07, roi.height_m = 0.2, roi.matched = true;
  r.steps[0].rois = {roi, roi};
  r.steps[0].rois[1].matched = false;
  return r;
}

class RunMcap : public RunRecordTest {};

}  // namespace

TEST_F(RunMcap, ChannelsSchemasAndCountsAreFoxglovesAndIndexed) {
  const RunRecord r = recordWithRois();
  const fs::path file = root / "run.mcap";
  writeRunMcap(r, file.string(), paperGeometry());
  mcap::McapReader reader(file.string());
  EXPECT_EQ(reader.header().profile, "");
  const McapContents c = readMcap(reader);
  const std::map<std::string, std::string> expected = {{"/tf", "foxglove.FrameTransform"},
                                                       {"/scene", "foxglove.SceneUpdate"},
                                                       {"/camera/points", "foxglove.PointCloud"},
                                                       {"/log", "foxglove.Log"}};
  EXPECT_EQ(c.schema_of, expected);
  for (const auto& [topic, schema] : expected) {
    EXPECT_EQ(c.encoding_of.at(topic), "jsonschema/json") << topic;
    EXPECT_EQ(c.schemas.at(schema)["title"], schema);
  }
  // Steps: 3, their phases all different; key frames: 2, one with the finger spaces.
  EXPECT_EQ(c.messages.at("/log").size(), 4u) << "three phases and the outcome";
  EXPECT_EQ(c.messages.at("/scene").size(), 4u) << "one a step, one for E1/E2";
  EXPECT_EQ(c.messages.at("/camera/points").size(), 2u);
  EXPECT_EQ(c.messages.at("/tf").size(), 3u * 2 + 2 + 2 + 1) << "commanded and estimated a step, tracked and true "
                                                                "in one, two cameras, one gripper";
  for (const auto& [topic, list] : c.messages)
    for (std::size_t i = 0; i < list.size(); ++i) {
      EXPECT_TRUE(matches(c.schemas.at(c.schema_of.at(topic)), list[i], topic + "[" + std::to_string(i) + "]"));
      if (topic == "/scene" && list[i]["entities"].empty()) continue;  // a step with nothing to draw
      const nlohmann::json& stamp = topic == "/scene" ? list[i]["entities"][0]["timestamp"] : list[i]["timestamp"];
      EXPECT_EQ(stamp["sec"].get<std::uint64_t>() * 1000000000u + stamp["nsec"].get<std::uint64_t>(),
                c.log_times.at(topic)[i])
          << topic;
    }
  nlohmann::json no_lifetime = c.messages.at("/scene")[0];
  no_lifetime["entities"][0].erase("lifetime");
  EXPECT_FALSE(matches(c.schemas.at("foxglove.SceneUpdate"), no_lifetime, "")) << "the check checks";
  // The summary: statistics and chunk indexes (Foxglove seeks with them), zstd chunks.
  ASSERT_TRUE(reader.statistics().has_value());
  EXPECT_EQ(reader.statistics()->message_count, reader.messages().size());
  EXPECT_EQ(reader.statistics()->channel_count, 4u);
  EXPECT_GE(reader.statistics()->chunk_count, 1u);
  int chunk_indexes = 0;
  reader.forEachRecord([&](const mcap::Record& rec) {
    if (const auto* ci = std::get_if<mcap::ChunkIndex>(&rec)) {
      ++chunk_indexes;
      EXPECT_EQ(ci->compression, "zstd");
      EXPECT_FALSE(ci->message_index_offsets.empty());
    }
  });
  EXPECT_EQ(chunk_indexes, int(reader.statistics()->chunk_count));
  const std::vector<mcap::Metadata> meta = reader.metadata();
  ASSERT_EQ(meta.size(), 1u);
  EXPECT_EQ(meta[0].name, "vsgrasp-run");
  EXPECT_EQ(meta[0].metadata.at("object"), "water_bottle");
  EXPECT_EQ(meta[0].metadata.at("outcome"), "object not touched");
}

TEST_F(RunMcap, EntitiesLogAndCloudSayWhatTheRunSaid) {
  RunRecord r = recordWithRois();
  r.summary.outcome = Outcome::Error, r.summary.error = "camera 'sim': no frame";
  const fs::path file = root / "run.mcap";
  writeRunMcap(r, file.string(), paperGeometry());
  mcap::McapReader reader(file.string());
  const McapContents c = readMcap(reader);
  const StepRecord& a = r.steps[1];  // t = 1.9: object, gripper, target, true object
  const nlohmann::json* gripper = sceneEntity(c, a.time_s, "gripper");
  ASSERT_NE(gripper, nullptr);
  EXPECT_EQ(gripper->at("frame_id"), "base");
  EXPECT_TRUE(position(gripper->at("spheres")[0]).isApprox(*a.gripper, 1e-12));
  const double size_x = gripper->at("spheres")[0]["size"]["x"];
  EXPECT_GT(size_x, 0.005);  // 2 sigma of 1 to 3 cm each way
  EXPECT_LT(size_x, 0.13);
  const nlohmann::json* object = sceneEntity(c, a.time_s, "object");
  ASSERT_NE(object, nullptr);
  EXPECT_TRUE(position(object->at("cylinders")[0]).isApprox(*a.object, 1e-12));
  EXPECT_EQ(object->at("cylinders")[0]["size"]["z"], 0.23);
  const nlohmann::json* truth = sceneEntity(c, a.time_s, "true_object");
  ASSERT_NE(truth, nullptr);
  EXPECT_NEAR(position(truth->at("cylinders")[0]).z(), a.true_object->z() + 0.115, 1e-12) << "from its base";
  ASSERT_NE(sceneEntity(c, a.time_s, "target"), nullptr);
  // The ROIs of the first step, living until the next step (a tenth more); the last step's entities live on.
  const nlohmann::json* roi = sceneEntity(c, 0.0, "roi/1");
  ASSERT_NE(roi, nullptr);
  EXPECT_EQ(roi->at("lifetime")["sec"], 2);
  EXPECT_EQ(roi->at("lifetime")["nsec"], 90000000);
  EXPECT_EQ(sceneEntity(c, 0.0, "object"), nullptr) << "nothing seen yet";
  // E1 and E2 where the key frame placed them: E1's centre (-(opening + f_w) / 2, 0, -f_l / 2) in the gripper basis.
  const nlohmann::json* e1 = sceneEntity(c, 1.9, "E1");
  ASSERT_NE(e1, nullptr);
  const Eigen::Isometry3d& T = *r.snapshots[1].T_base_gripper;
  EXPECT_TRUE(position(e1->at("cubes")[0]).isApprox(T * Eigen::Vector3d(-0.065, 0, -0.03), 1e-9));
  EXPECT_NEAR(e1->at("cubes")[0]["size"]["x"].get<double>(), 0.02 + 2 * 0.04, 1e-12);
  EXPECT_EQ(e1->at("lifetime")["sec"], 0) << "the last key frame's: no later one";
  ASSERT_NE(sceneEntity(c, 1.9, "E2"), nullptr);
  // The log: the phases in order, then the outcome with its error.
  const auto& log = c.messages.at("/log");
  ASSERT_EQ(log.size(), 4u);
  EXPECT_EQ(log[0]["message"], "phase detect");
  EXPECT_EQ(log[1]["message"], "phase approach");
  EXPECT_EQ(log[2]["message"], "phase close");
  EXPECT_EQ(log[0]["level"], 2);
  EXPECT_EQ(log[3]["message"], "outcome: error: camera 'sim': no frame");
  EXPECT_EQ(log[3]["level"], 4);
  EXPECT_EQ(c.log_times.at("/log")[3], std::uint64_t(std::llround(r.summary.time_s * 1e9)));
  writeRunMcap(recordWithRois(), file.string(), paperGeometry());  // object not touched: lifted
  mcap::McapReader lifted(file.string());
  const nlohmann::json last = readMcap(lifted).messages.at("/log").back();
  EXPECT_EQ(last["message"], "outcome: object not touched (success)");
  EXPECT_EQ(last["level"], 2);
  // The 4x3 key frame, every 2nd pixel each way: (0,0), (2,0), (2,2); (0,2) has no depth.
  const nlohmann::json& cloud = c.messages.at("/camera/points")[0];
  EXPECT_EQ(cloud["frame_id"], "head_camera_optical");
  EXPECT_EQ(cloud["point_stride"], 16);
  const std::vector<std::uint8_t> data = fromBase64(cloud["data"]);
  ASSERT_EQ(data.size(), 3u * 16);
  const Cloud::Ptr full = frameToCloud(r.snapshots[0].frame);
  float x;
  std::memcpy(&x, data.data() + 16, 4);
  EXPECT_EQ(x, full->at(2, 0).x);
  EXPECT_EQ(data[16 + 12], r.snapshots[0].frame.color.at<cv::Vec3b>(0, 2)[2]) << "red from BGR";
}

TEST_F(RunMcap, KeyFrameCloudsStayUnderTheLimit) {
  RunRecord r;
  PinholeIntrinsics k;
  k.width = 1280, k.height = 720, k.fx = k.fy = 900, k.cx = 640, k.cy = 360;
  Snapshot s;
  s.name = "object_detected", s.frame = makeEmptyFrame(k), s.time_s = 1;
  s.frame.depth.setTo(1.0);
  r.snapshots.push_back(s);
  const fs::path file = root / "big.mcap";
  writeRunMcap(r, file.string(), {});
  mcap::McapReader reader(file.string());
  const McapContents c = readMcap(reader);
  const std::size_t points = fromBase64(c.messages.at("/camera/points")[0]["data"]).size() / 16;
  EXPECT_LE(points, kRunMcapMaxPoints);
  EXPECT_EQ(points, 320u * 180) << "every 4th pixel each way: every 3rd would be more than the limit";
}

TEST_F(RunMcap, SavedWithTheRunFolderWhichStillLoads) {
  RunRecord r = handMadeRecord();
  r.metadata.config_dir = (fs::path(VSGRASP_TEST_SOURCE_DIR).parent_path() / "configs").string();
  r.metadata.profile = "vsgrasp";
  saveRunRecord(r, run.string());
  EXPECT_TRUE(fs::exists(run / "run.mcap"));
  EXPECT_EQ(readJson(run / "run.json")["mcap"], "run.mcap");
  EXPECT_FALSE(temporariesLeft());
  expectSameRecord(r, loadRunRecord(run.string()));
  {
    mcap::McapReader reader((run / "run.mcap").string());
    const McapContents c = readMcap(reader);
    EXPECT_NE(sceneEntity(c, 1.9, "E1"), nullptr) << "robot.yaml found through config_dir";
    const nlohmann::json* object = sceneEntity(c, 1.9, "object");
    ASSERT_NE(object, nullptr);
    EXPECT_EQ(object->at("cylinders").size(), 1u) << "objects.yaml's water_bottle";
  }
  // A record from elsewhere (its config_dir not here): no finger spaces, the object a sphere.
  const RunMcapGeometry none = runMcapGeometry(handMadeRecord().metadata);
  EXPECT_FALSE(none.object || none.gripper);
  saveRunRecord(handMadeRecord(), run.string());
  mcap::McapReader reader((run / "run.mcap").string());
  const McapContents c = readMcap(reader);
  EXPECT_EQ(sceneEntity(c, 1.9, "E1"), nullptr);
  ASSERT_NE(sceneEntity(c, 1.9, "object"), nullptr);
  EXPECT_EQ(sceneEntity(c, 1.9, "object")->at("spheres").size(), 1u);
  // Nowhere to write: an Error naming the file, nothing left.
  const std::string blocked = (root / "no_such_dir" / "run.mcap").string();
  EXPECT_NE(errorOf([&] { writeRunMcap(r, blocked); }).find(blocked), std::string::npos);
  EXPECT_FALSE(fs::exists(root / "no_such_dir"));
}
