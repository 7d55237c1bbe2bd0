// `vsgrasp features detect IMAGE ...` and `vsgrasp bench features SEQ_DIR...`.
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "command_registry.h"
#include "frame_options.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/perception/features.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

// Best of `runs` detect+describe times on one thread.
double timeDetect(cv::Feature2D& f, const cv::Mat& img, const cv::Mat& mask, int runs, std::vector<cv::KeyPoint>& kps,
                  cv::Mat& desc) {
  double best = 1e300;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f.detectAndCompute(img, mask, kps, desc);
    best = std::min(best, msSince(t0));
  }
  return best;
}

struct FeaturesDetectOptions : CommonOptions {
  std::string image, mask, out, detector = "surf";
  double hessian = -1;
};

// IMAGE: an image file as it is, or the colour image of the first frame of a
// frame source (PCD, TUM or PNG-pair folder, ROS bag), read with --topic and --organise.
cv::Mat featuresInputImage(const FeaturesDetectOptions& o) {
  std::error_code ec;
  const std::string ext = fs::path(o.image).extension().string();
  if (fs::is_regular_file(o.image, ec) && ext != ".pcd" && ext != ".bag") return readImageFile(o.image);
  auto source = openFrameSource(o.image, o.frameSource());
  const std::optional<RgbdFrame> frame = source->next();
  if (!frame) throw Error(o.image + ": holds no frames");
  if (frame->color.empty()) throw Error(o.image + ": the frame has no colour image");
  return frame->color;
}

void runFeaturesDetect(const FeaturesDetectOptions& o) {
  cv::setNumThreads(1);
  FeatureParams p = parseFeatureParams(ConfigNode::loadFile(defaultConfigDir() + "/perception.yaml").child("features"));
  p.detector = o.detector;
  if (o.hessian >= 0) p.hessian_threshold = o.hessian;
  cv::Ptr<cv::Feature2D> det = makeFeatureDetector(p);
  const cv::Mat img = featuresInputImage(o);
  if (img.depth() != CV_8U)
    throw Error(o.image + ": image must be 8 bits per channel (got " + std::to_string(img.elemSize1() * 8) + "-bit)");
  cv::Mat mask;
  if (!o.mask.empty()) {
    mask = readImageFile(o.mask);
    if (mask.type() != CV_8UC1 || mask.size() != img.size())
      throw Error(o.mask + ": mask must be an 8-bit single-channel image of the image's size (" +
                  std::to_string(img.cols) + "x" + std::to_string(img.rows) + ")");
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  const double ms = timeDetect(*det, img, mask, 5, kps, desc);
  writeViaTemporary(o.out, [&](const std::string& tmp) {
    cv::FileStorage fsw(tmp, cv::FileStorage::WRITE);
    if (!fsw.isOpened()) return false;
    cv::write(fsw, "keypoints", kps);
    fsw << "descriptors" << desc;
    fsw << "detector" << p.detector;
    return true;
  });
  if (o.json)
    printJson(nlohmann::json{{"keypoints", kps.size()}, {"ms", ms}});
  else
    std::printf("%s: %zu keypoints (%s) in %.2f ms (best of 5, one thread) -> %s\n", o.image.c_str(), kps.size(),
                p.detector.c_str(), ms, o.out.c_str());
}

// ---- bench features: repeatability and matching score (Mikolajczyk et al. 2005) ----

cv::Matx33d readHomography(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open homography file");
  cv::Matx33d H;
  for (int i = 0; i < 9; ++i)
    if (!(in >> H.val[i])) throw Error(path + ": expected 9 numbers (3x3, row-major)");
  return H;
}

cv::Point2d mapPoint(const cv::Matx33d& H, cv::Point2d p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

// Local linear scale of H at p: sqrt(|det J|).
double localScale(const cv::Matx33d& H, cv::Point2d p) {
  const double e = 0.5;
  const cv::Point2d a = mapPoint(H, p), bx = mapPoint(H, p + cv::Point2d(e, 0)),
                    by = mapPoint(H, p + cv::Point2d(0, e));
  const double j00 = (bx.x - a.x) / e, j10 = (bx.y - a.y) / e, j01 = (by.x - a.x) / e, j11 = (by.y - a.y) / e;
  return std::sqrt(std::abs(j00 * j11 - j01 * j10));
}

constexpr double kMaxPixelError = 2.5, kMaxScaleRatio = 1.4;

struct PairScore {
  int n1 = 0, n2 = 0, correspondences = 0, correct_matches = 0;
  double repeatability() const { return std::min(n1, n2) ? double(correspondences) / std::min(n1, n2) : 0; }
  double matchingScore() const { return std::min(n1, n2) ? double(correct_matches) / std::min(n1, n2) : 0; }
};

bool corresponds(const cv::KeyPoint& a, const cv::KeyPoint& b, const cv::Matx33d& H) {
  const cv::Point2d m = mapPoint(H, a.pt);
  if (std::hypot(m.x - b.pt.x, m.y - b.pt.y) > kMaxPixelError) return false;
  const double ratio = (b.size / a.size) / localScale(H, a.pt);
  return ratio <= kMaxScaleRatio && ratio >= 1.0 / kMaxScaleRatio;
}

PairScore scorePair(const std::vector<cv::KeyPoint>& k1, const cv::Mat& d1, const std::vector<cv::KeyPoint>& k2,
                    const cv::Mat& d2, const cv::Matx33d& H, cv::Size size2, cv::Size size1, int norm) {
  const cv::Matx33d Hinv = H.inv();
  // Only keypoints seen in both images count.
  std::vector<int> in1, in2;
  for (int i = 0; i < int(k1.size()); ++i) {
    const cv::Point2d m = mapPoint(H, k1[i].pt);
    if (m.x >= 0 && m.y >= 0 && m.x < size2.width && m.y < size2.height) in1.push_back(i);
  }
  for (int j = 0; j < int(k2.size()); ++j) {
    const cv::Point2d m = mapPoint(Hinv, k2[j].pt);
    if (m.x >= 0 && m.y >= 0 && m.x < size1.width && m.y < size1.height) in2.push_back(j);
  }
  PairScore s;
  s.n1 = int(in1.size());
  s.n2 = int(in2.size());
  // Greedy one-to-one correspondences, closest first.
  struct C {
    double d;
    int i, j;
  };
  std::vector<C> cand;
  for (int i : in1) {
    const cv::Point2d m = mapPoint(H, k1[i].pt);
    for (int j : in2)
      if (std::abs(k2[j].pt.x - m.x) <= kMaxPixelError && std::abs(k2[j].pt.y - m.y) <= kMaxPixelError &&
          corresponds(k1[i], k2[j], H))
        cand.push_back({std::hypot(k2[j].pt.x - m.x, k2[j].pt.y - m.y), i, j});
  }
  std::sort(cand.begin(), cand.end(), [](const C& a, const C& b) { return a.d < b.d; });
  std::vector<char> u1(k1.size()), u2(k2.size());
  for (const C& c : cand)
    if (!u1[c.i] && !u2[c.j]) u1[c.i] = u2[c.j] = 1, ++s.correspondences;
  // Matching score: nearest neighbour in descriptor space that is also a correspondence.
  if (!d1.empty() && !d2.empty() && !in2.empty()) {
    cv::Mat sub2(int(in2.size()), d2.cols, d2.type());
    for (std::size_t j = 0; j < in2.size(); ++j) d2.row(in2[j]).copyTo(sub2.row(int(j)));
    cv::BFMatcher bf(norm, true);  // cross-checked nearest neighbours: one-to-one
    cv::Mat sub1(int(in1.size()), d1.cols, d1.type());
    for (std::size_t i = 0; i < in1.size(); ++i) d1.row(in1[i]).copyTo(sub1.row(int(i)));
    std::vector<cv::DMatch> matches;
    if (!in1.empty()) bf.match(sub1, sub2, matches);
    for (const auto& m : matches)
      if (corresponds(k1[in1[m.queryIdx]], k2[in2[m.trainIdx]], H)) ++s.correct_matches;
  }
  return s;
}

cv::Mat readSequenceImage(const fs::path& dir, int i) {
  for (const char* ext : {".ppm", ".pgm", ".png", ".jpg"}) {
    const fs::path p = dir / ("img" + std::to_string(i) + ext);
    if (fs::exists(p)) return readImageFile(p.string());
  }
  throw Error(dir.string() + ": no img" + std::to_string(i) + ".{ppm,pgm,png,jpg}");
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

struct FeaturesBenchOptions : CommonOptions {
  std::vector<std::string> dirs;
  std::vector<std::string> detectors = {"surf", "sift", "orb", "akaze"};
  int runs = 5;
};

void runFeaturesBench(const FeaturesBenchOptions& o) {
  cv::setNumThreads(1);
  const FeatureParams base =
      parseFeatureParams(ConfigNode::loadFile(defaultConfigDir() + "/perception.yaml").child("features"));
  nlohmann::json out = {{"criterion",
                         "position error <= 2.5 px after mapping with H, size ratio within 1.4 of H's "
                         "local scale, greedy one-to-one; keypoints outside the common area ignored"},
                        {"threads", 1},
                        {"sequences", nlohmann::json::object()}};
  std::printf(
      "correspondence: position error <= %.1f px after mapping with H, size ratio within %.1f of H's local "
      "scale, greedy one-to-one\n",
      kMaxPixelError, kMaxScaleRatio);
  auto detectorNamed = [&](const std::string& name) {
    FeatureParams p = base;
    p.detector = name;
    return makeFeatureDetector(p);
  };
  cv::Mat vga;  // img1 of the first sequence at 640x480: the timing the targets name
  for (const std::string& dir : o.dirs) {
    std::vector<cv::Mat> imgs;
    for (int i = 1; i <= 6; ++i) imgs.push_back(readSequenceImage(dir, i));
    if (vga.empty()) cv::resize(imgs[0], vga, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    const std::string name = fs::path(dir).filename().string().empty() ? dir : fs::path(dir).filename().string();
    std::printf("\n%s\n%-6s %5s %7s %7s %7s %9s\n", name.c_str(), "det", "pair", "kp1", "kpN", "repeat", "match");
    for (const std::string& dn : o.detectors) {
      auto det = detectorNamed(dn);
      std::vector<cv::KeyPoint> k1;
      cv::Mat d1;
      std::vector<double> times;
      det->detectAndCompute(imgs[0], cv::noArray(), k1, d1);
      for (int k = 2; k <= 6; ++k) {
        const cv::Matx33d H = readHomography((fs::path(dir) / ("H1to" + std::to_string(k) + "p")).string());
        std::vector<cv::KeyPoint> k2;
        cv::Mat d2;
        times.push_back(timeDetect(*det, imgs[k - 1], cv::Mat(), 1, k2, d2));
        const PairScore s = scorePair(k1, d1, k2, d2, H, imgs[k - 1].size(), imgs[0].size(), det->defaultNorm());
        std::printf("%-6s  1-%d %7d %7d %6.1f%% %8.1f%%\n", dn.c_str(), k, s.n1, s.n2, 100 * s.repeatability(),
                    100 * s.matchingScore());
        out["sequences"][name][dn]["pairs"].push_back({{"pair", "1-" + std::to_string(k)},
                                                       {"keypoints_1", s.n1},
                                                       {"keypoints_n", s.n2},
                                                       {"correspondences", s.correspondences},
                                                       {"repeatability", s.repeatability()},
                                                       {"matching_score", s.matchingScore()}});
      }
      out["sequences"][name][dn]["detect_describe_ms_median"] = median(times);
    }
  }
  // Timing at 640x480, and on ROI-sized crops: time should fall with the area.
  std::printf("\n640x480 detect+describe, one thread, median of %d runs\n%-6s %9s %9s %12s %12s\n", o.runs, "det",
              "keypoints", "ms", "ms 1/4 area", "ms 1/16 area");
  for (const std::string& dn : o.detectors) {
    auto det = detectorNamed(dn);
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    auto med = [&](const cv::Mat& img) {
      std::vector<double> t;
      for (int r = 0; r < o.runs; ++r) t.push_back(timeDetect(*det, img, cv::Mat(), 1, kps, desc));
      return median(t);
    };
    const double quarter = med(vga(cv::Rect(160, 120, 320, 240)).clone());
    const double sixteenth = med(vga(cv::Rect(240, 180, 160, 120)).clone());
    const double full = med(vga);
    std::printf("%-6s %9zu %9.2f %12.2f %12.2f\n", dn.c_str(), kps.size(), full, quarter, sixteenth);
    out["vga"][dn] = {
        {"keypoints", kps.size()}, {"ms", full}, {"ms_quarter_area", quarter}, {"ms_sixteenth_area", sixteenth}};
  }
  if (o.json) printJson(out);
}

}  // namespace

const CommandRegistration kFeaturesGroup{{"features", "Local features (SURF by default)"}};

const CommandRegistration kFeaturesDetectCommand{
    {"features detect", "Detect and describe keypoints, write them with cv::FileStorage", kJson | kFrameSource,
     "print {\"keypoints\": N, \"ms\": T}"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<FeaturesDetectOptions>();
      cmd->add_option("IMAGE", o->image,
                      "8-bit image, or a frame source (PCD, TUM or PNG-pair folder, ROS bag): its first colour image")
          ->required();
      cmd->add_option("--detector", o->detector, "surf | sift | orb | akaze")->capture_default_str();
      cmd->add_option("--hessian", o->hessian, "SURF Hessian threshold (default: configs/perception.yaml)");
      cmd->add_option("--mask", o->mask, "8-bit mask image: keypoints only where non-zero");
      cmd->add_option("--out", o->out, "output .yml (nodes keypoints, descriptors)")->required();
      cmd->callback([o] { runFeaturesDetect(*o); });
      return o.get();
    }};

const CommandRegistration kBenchFeaturesCommand{
    {"bench features", "Repeatability, matching score and speed on Oxford-style sequences", kJson,
     "print the figures as JSON"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<FeaturesBenchOptions>();
      cmd->add_option("SEQ_DIR", o->dirs, "folders with img1..img6 and H1to2p..H1to6p")->required();
      cmd->add_option("--detectors", o->detectors, "subset of surf sift orb akaze");
      cmd->add_option("--runs", o->runs, "timing runs")->check(CLI::Range(1, 100))->capture_default_str();
      cmd->callback([o] { runFeaturesBench(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
