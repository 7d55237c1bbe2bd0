// The grasp run folder (run_record.h): a hand-made record survives save and
// load unchanged; other format names and versions, unversioned old folders,
// missing and corrupt files are refused naming the file; a failed save leaves
// nothing behind. No simulator: this links vsgrasp_grasp only.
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

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/run_record.h"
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

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no vsgrasp::Error thrown)";
}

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
