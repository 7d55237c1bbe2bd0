// `vsgrasp db build|info` and `vsgrasp bench db` (paper Fig. "Matching time by method").
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "command_registry.h"
#include "frame_options.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/clouds/tum.h"
#include "vsgrasp/perception/object_detector.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

struct BuildOptions : CommonOptions {
  std::string object, out;
  std::vector<std::string> frames;
  std::vector<int> labels;  // one for all frames, or one per FRAMES path
};

void runBuild(const BuildOptions& o) {
  const ObjectSpec object = loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object);
  DetectorParams p = loadDetectorParams(o.config_dir + "/perception.yaml");
  if (!o.camera_profile.empty()) applyCameraProfile(p.roi, o.config_dir + "/perception.yaml", o.camera_profile);
  RoiExtractor rois(p.roi);
  auto detector = makeFeatureDetector(p.features);
  ReferenceDatabase db;
  db.object = object.name;
  db.feature_params = p.features;
  const FrameSourceOptions source_options = o.frameSource();
  int frames = 0, skipped = 0;
  if (!o.labels.empty() && o.labels.size() != 1 && o.labels.size() != o.frames.size())
    throw Error("db build: --label takes one label for all FRAMES or one per FRAMES path (" +
                std::to_string(o.labels.size()) + " labels, " + std::to_string(o.frames.size()) + " paths)");
  for (std::size_t f = 0; f < o.frames.size(); ++f) {
    const std::string& path = o.frames[f];
    // A labelled PCD (mOSD) names the object's region directly.
    if (!o.labels.empty()) {
      const int label = o.labels.size() == 1 ? o.labels[0] : o.labels[f];
      std::error_code ec;
      if (fs::is_directory(path, ec) && (isTumFolder(path) || isPngPairFolder(path)))
        throw Error(path + ": --label needs labelled PCD files (mOSD), not a TUM or PNG-pair folder");
      PcdFolderSource src(path, 1.0 / 30.0, std::nullopt, source_options);
      while (const auto frame = src.next()) {
        const std::string& file = src.lastFile();
        const std::vector<std::uint32_t>& labels = src.lastLabels();
        if (labels.empty()) throw Error(file + ": --label given but the PCD has no label field");
        cv::Mat mask(frame->height(), frame->width(), CV_8UC1, cv::Scalar(0));
        for (std::size_t i = 0; i < labels.size(); ++i)
          if (mosdLabelSelects(labels[i], label) && std::isfinite(frame->depth.ptr<float>()[i])) mask.data[i] = 255;
        ++frames;
        auto ref = makeReference(*frame, object, rois, *detector, p.roi_margin_px, mask);
        if (!ref || ref->features.keypoints.size() < 4) {
          ++skipped;
          std::printf("%s: label %d gives no usable reference\n", file.c_str(), label);
          continue;
        }
        ref->source = file;
        db.references.push_back(std::move(*ref));
      }
      continue;
    }
    auto source = openFrameSource(path, source_options);
    while (auto frame = source->next()) {
      ++frames;
      auto ref = makeReference(*frame, object, rois, *detector, p.roi_margin_px);
      if (!ref || ref->features.keypoints.size() < 4) {
        ++skipped;
        continue;
      }
      ref->source = path;
      db.references.push_back(std::move(*ref));
    }
  }
  if (db.references.empty())
    throw Error("db build: no frame gave a reference for '" + object.name + "' (" + std::to_string(frames) +
                " frames, none with an ROI of its size and enough features)");
  db.save(o.out);
  std::printf("%s: %zu references of %s from %d frames (%d without a usable ROI)\n", o.out.c_str(),
              db.references.size(), object.name.c_str(), frames, skipped);
}

void runInfo(const std::string& path, bool json) {
  const ReferenceDatabase db = ReferenceDatabase::load(path);
  std::size_t kps = 0, kmin = SIZE_MAX, kmax = 0;
  for (const auto& r : db.references) {
    kps += r.features.keypoints.size();
    kmin = std::min(kmin, r.features.keypoints.size());
    kmax = std::max(kmax, r.features.keypoints.size());
  }
  const double mean = db.references.empty() ? 0 : double(kps) / db.references.size();
  if (json) {
    printJson(nlohmann::json{{"path", path},
                             {"version", ReferenceDatabase::kVersion},
                             {"object", db.object},
                             {"detector", db.feature_params.detector},
                             {"hessian_threshold", db.feature_params.hessian_threshold},
                             {"extended", db.feature_params.extended},
                             {"upright", db.feature_params.upright},
                             {"references", db.references.size()},
                             {"keypoints_mean", mean},
                             {"keypoints_min", db.references.empty() ? 0 : kmin},
                             {"keypoints_max", kmax}});
    return;
  }
  std::printf("%s: version %u, object %s, %zu references\n", path.c_str(), ReferenceDatabase::kVersion,
              db.object.c_str(), db.references.size());
  std::printf("  features  %s (hessian %.0f, %s, %s)\n", db.feature_params.detector.c_str(),
              db.feature_params.hessian_threshold, db.feature_params.extended ? "128" : "64",
              db.feature_params.upright ? "upright" : "oriented");
  std::printf("  keypoints per reference: mean %.1f, min %zu, max %zu\n", mean, db.references.empty() ? 0 : kmin, kmax);
}

// ---- bench db: matching time per frame against database size ----

struct DbBenchOptions : CommonOptions {
  std::string frame, out = "bench_db";
  std::vector<int> sizes = {10, 20, 50, 100, 200, 500, 1000};
  int frames = 10;
};

// Query ROIs' frame: a real one when given, else the generated demo scene.
RgbdFrame benchFrame(const DbBenchOptions& o, std::string& frame_name) {
  frame_name = "generated table scene";
  if (!o.frame.empty()) {
    auto src = openFrameSource(o.frame, o.frameSource());
    auto f = src->next();
    if (!f) throw Error(o.frame + ": holds no frames");
    frame_name = o.frame;
    return *f;
  }
  SyntheticScene s = demoTableScene();
  for (std::size_t i = 0; i < s.cylinders.size(); ++i) {
    s.cylinders[i].material.texture = makeLabelTexture(unsigned(100 + i));
    s.cylinders[i].material.texture_size_m = {2 * M_PI * s.cylinders[i].radius_m, s.cylinders[i].height_m};
  }
  return s.render(defaultSyntheticIntrinsics(), demoCameraPose());
}

// References: features of generated label patches.
std::vector<IndexedFeatures> labelReferences(int n, cv::Feature2D& detector, const MatchParams& m) {
  std::vector<IndexedFeatures> refs;
  for (int i = 0; i < n; ++i) {
    FeatureSet fs;
    cv::Mat grey;
    cv::cvtColor(makeLabelTexture(unsigned(1000 + i), 160, 200), grey, cv::COLOR_BGR2GRAY);
    detector.detectAndCompute(grey, cv::noArray(), fs.keypoints, fs.descriptors);
    fs.region = cv::Rect(0, 0, 160, 200);
    refs.emplace_back(std::move(fs), m);
  }
  return refs;
}

// Median matching time per frame against the first n references (all, or the probabilistic subset).
double medianMatchingMs(const DbBenchOptions& o, const DetectorParams& p, const std::vector<FeatureSet>& queries,
                        const std::vector<IndexedFeatures>& refs, int n, bool probabilistic) {
  ReferenceWeights w(std::size_t(n), p.database);
  std::mt19937_64 rng(1);
  std::vector<double> ms;
  for (int f = 0; f < o.frames; ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<int> picked;
    if (probabilistic)
      picked = w.pick(p.database.subset_size, rng);
    else
      for (int i = 0; i < n; ++i) picked.push_back(i);
    std::vector<bool> matched(picked.size(), false);
    for (std::size_t k = 0; k < picked.size(); ++k)
      for (const FeatureSet& q : queries)
        if (q.keypoints.size() >= 4 && matchFeatures(q, refs[picked[k]], p.matching).valid(p.matching))
          matched[k] = true;
    if (probabilistic) w.update(picked, matched);
    ms.push_back(msSince(t0));
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

// A PNG plot of the CSV when gnuplot is there; its path, or "".
std::string plotMatchingTime(const std::string& out, const fs::path& csv) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) return "";
  const fs::path png = fs::path(out) / "matching_time.png", gp = fs::path(out) / "matching_time.gp";
  std::ofstream(gp) << "set terminal pngcairo size 640,400\nset output '" << png.string()
                    << "'\nset datafile separator ';'\nset key top left\nset xlabel 'Size of the database'\n"
                       "set ylabel 'Matching time [ms]'\nplot '"
                    << csv.string()
                    << "' using 1:2 with linespoints title 'All references', '' using 1:3 with linespoints title "
                       "'Probabilistic database'\n";
  if (std::system(("gnuplot '" + gp.string() + "' 2>/dev/null").c_str()) == 0) return png.string();
  return "";
}

void runDbBench(const DbBenchOptions& o) {
  cv::setNumThreads(1);
  DetectorParams p = loadDetectorParams(o.config_dir + "/perception.yaml");
  if (!o.camera_profile.empty()) applyCameraProfile(p.roi, o.config_dir + "/perception.yaml", o.camera_profile);
  std::string frame_name;
  const RgbdFrame frame = benchFrame(o, frame_name);
  RoiExtractor rois(p.roi);
  const RoiResult r = rois.extract(frame);
  auto detector = makeFeatureDetector(p.features);
  std::vector<FeatureSet> queries;
  for (const Roi& roi : r.rois) queries.push_back(computeRoiFeatures(*detector, frame.color, roi, p.roi_margin_px));
  const std::vector<IndexedFeatures> refs = labelReferences(o.sizes.back(), *detector, p.matching);
  std::vector<double> all, prob;
  for (int n : o.sizes) {
    all.push_back(medianMatchingMs(o, p, queries, refs, n, false));
    prob.push_back(medianMatchingMs(o, p, queries, refs, n, true));
  }
  std::error_code ec;
  fs::create_directories(o.out, ec);
  const fs::path csv = fs::path(o.out) / "matching_time.csv";
  {
    std::ostringstream out;
    out << "size;all_ms;probabilistic_ms\n";
    for (std::size_t i = 0; i < o.sizes.size(); ++i) out << o.sizes[i] << ";" << all[i] << ";" << prob[i] << "\n";
    writeFileAtomically(csv.string(), out.str());
  }
  const std::string plot = plotMatchingTime(o.out, csv);
  const double ratio = prob.back() / prob.front();
  if (o.json) {
    printJson(nlohmann::json{{"sizes", o.sizes},
                             {"all_ms", all},
                             {"probabilistic_ms", prob},
                             {"probabilistic_ratio_largest_to_smallest", ratio},
                             {"subset_size", p.database.subset_size},
                             {"rois", queries.size()},
                             {"frame", frame_name},
                             {"csv", csv.string()},
                             {"plot", plot}});
    return;
  }
  std::printf("matching time per frame (median of %d frames, one thread), %zu ROIs of %s, K = %d\n", o.frames,
              queries.size(), frame_name.c_str(), p.database.subset_size);
  std::printf("%8s %12s %18s\n", "size", "all ms", "probabilistic ms");
  for (std::size_t i = 0; i < o.sizes.size(); ++i) std::printf("%8d %12.2f %18.2f\n", o.sizes[i], all[i], prob[i]);
  std::printf("probabilistic t(%d) / t(%d) = %.2f\nwrote %s%s%s\n", o.sizes.back(), o.sizes.front(), ratio,
              csv.string().c_str(), plot.empty() ? "" : " and ", plot.c_str());
}

}  // namespace

const CommandRegistration kDbGroup{{"db", "Reference databases (paper section IV)"}};

const CommandRegistration kDbBuildCommand{
    {"db build", "Build a database from RGB-D frames of one object", kRoiFrameSource | kConfigDir},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<BuildOptions>();
      cmd->add_option("--object", o->object, "object name (configs/objects.yaml)")->required();
      cmd->add_option("--out", o->out, "database file to write")->required();
      cmd->add_option("FRAMES", o->frames, "PCD files/folders, TUM or PNG-pair folders, ROS bags")->required();
      cmd->add_option(
             "--label", o->labels,
             "labelled PCD (mOSD): the reference ROI is the points of this label (a multiple of 10: all parts "
             "of its object, e.g. 30 = labels 30..39); one for all FRAMES or one per FRAMES path: 50,30 or --label "
             "50 --label 30")
          ->delimiter(',')
          ->allow_extra_args(false)
          ->check(CLI::Range(1, 1 << 30));
      cmd->callback([o] { runBuild(*o); });
      return o.get();
    }};

struct DbInfoOptions : CommonOptions {
  std::string path;
};

const CommandRegistration kDbInfoCommand{{"db info", "Describe a database file", kJson, "print one JSON object"},
                                         [](CLI::App& app_cmd) -> CommonOptions* {
                                           auto* cmd = &app_cmd;
                                           auto o = std::make_shared<DbInfoOptions>();
                                           cmd->add_option("FILE", o->path, "database file")->required();
                                           cmd->callback([o] { runInfo(o->path, o->json); });
                                           return o.get();
                                         }};

const CommandRegistration kBenchDbCommand{
    {"bench db", "Matching time per frame against database size: all references vs probabilistic",
     kConfigDir | kJson | kRoiFrameSource, "print {\"sizes\", \"all_ms\", \"probabilistic_ms\"}"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<DbBenchOptions>();
      cmd->add_option("--frame", o->frame, "query frame: its first (default: a generated table scene)");
      cmd->add_option("--frames", o->frames, "frames timed per size")
          ->check(CLI::Range(1, 10000))
          ->capture_default_str();
      cmd->add_option("--sizes", o->sizes, "database sizes (ascending)");
      cmd->add_option("--out", o->out, "folder for matching_time.csv and .png")->capture_default_str();
      cmd->callback([o] {
        if (o->sizes.empty() || !std::is_sorted(o->sizes.begin(), o->sizes.end()) || o->sizes.front() < 1)
          throw Error("bench db: --sizes must be positive and ascending");
        runDbBench(*o);
      });
      return o.get();
    }};

}  // namespace vsgrasp::cli
