// `vsgrasp bench segment PATH... [--json]`: ROI pipeline speed (PCD files or
// folders, ROS bags) and, on frames with a `label` field (mOSD), object
// recall and precision, side by side with PCL's peers on the same frames:
// the organised segmentation, and supervoxels + LCCP as PCL's example runs it
// and with extended convexity + sanity criterion (pcl_peer.h). Every method is
// scored the same way: objects in the size range count, a hit is IoU >= 0.5.
// A peer's segments go through our size filter, like our regions, for the
// headline figure; its "segments" figures score every segment before that
// filter, the most the PCL classes can do. Per set of frames (each PATH, or
// --sets, or the mOSD categories) and overall. One thread.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <fnmatch.h>
#include <malloc.h>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <iostream>

#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "command_registry.h"
#include "frame_options.h"
#include "pcl_peer.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/perception/impl/cylinder_size_filter.hpp"
#include "vsgrasp/perception/roi_extractor.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

struct BenchSegmentOptions : CommonOptions {
  std::vector<std::string> paths;
  int repeats = 3;
  bool no_peer = false, verbose = false;
  std::vector<std::string> sets, peers{"organised", "lccp", "lccp_ec_sc"};
  bool split_mosd = false;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const std::size_t i = std::size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// Ground truth of a labelled frame: mOSD labels 0 invalid, 1..9 background,
// 10k..10k+9 = parts of object k (k >= 2).
struct GroundTruth {
  std::vector<int> object_of_point;             // -1 = none
  std::vector<std::vector<int>> object_points;  // per object
  std::vector<bool> in_range;                   // counts for recall
};

GroundTruth groundTruth(const PcdContents& pcd, const SizeBounds& b) {
  GroundTruth gt;
  gt.object_of_point.assign(pcd.labels.size(), -1);
  std::map<std::uint32_t, int> ids;
  for (std::size_t i = 0; i < pcd.labels.size(); ++i) {
    if (pcd.labels[i] < 20 || !std::isfinite((*pcd.cloud)[i].z)) continue;
    const auto key = pcd.labels[i] / 10;
    auto it = ids.find(key);
    if (it == ids.end()) {
      it = ids.emplace(key, int(gt.object_points.size())).first;
      gt.object_points.emplace_back();
    }
    gt.object_of_point[i] = it->second;
    gt.object_points[it->second].push_back(int(i));
  }
  // The size range: the same bounds the filter applies, measured the same way
  // (PCA axis: mOSD has no camera pose).
  for (const auto& pts : gt.object_points) {
    std::vector<Eigen::Vector3f> xyz;
    for (int i : pts) xyz.push_back((*pcd.cloud)[i].getVector3fMap());
    const RegionShape s = measureShape(xyz, std::nullopt);
    const int n = int(pts.size());
    gt.in_range.push_back(n >= b.min_pixels && n <= b.max_pixels && s.width_m >= b.min_width_m &&
                          s.width_m <= b.max_width_m && s.height_m >= b.min_height_m && s.height_m <= b.max_height_m);
  }
  return gt;
}

struct Score {
  int objects = 0, found = 0, rois = 0, correct = 0, objects_total = 0;
  void add(const GroundTruth& gt, const std::vector<const pcl::Indices*>& rois_in) {
    objects_total += int(gt.object_points.size());
    std::vector<bool> found_obj(gt.object_points.size(), false);
    for (const pcl::Indices* roi : rois_in) {
      std::map<int, int> inter;
      for (auto i : *roi)
        if (gt.object_of_point[i] >= 0) ++inter[gt.object_of_point[i]];
      bool ok = false;
      for (const auto& [obj, n] : inter) {
        const double iou = double(n) / double(roi->size() + gt.object_points[obj].size() - n);
        if (iou >= 0.5) ok = true, found_obj[obj] = true;
      }
      ++rois;
      correct += ok;
    }
    for (std::size_t o = 0; o < found_obj.size(); ++o)
      if (gt.in_range[o]) ++objects, found += found_obj[o];
  }
  double recall() const { return objects ? double(found) / objects : NAN; }
  double precision() const { return rois ? double(correct) / rois : NAN; }
};

// Per object: its best IoU with any candidate region and with any ROI, and
// why the best region was rejected. For tuning on principle, not by trial.
void explain(const std::string& file, const GroundTruth& gt, const RoiResult& r) {
  std::printf("%s\n", fs::path(file).filename().c_str());
  auto iou = [&](const pcl::Indices& idx, int obj) {
    int n = 0;
    for (auto i : idx) n += gt.object_of_point[i] == obj;
    return double(n) / double(idx.size() + gt.object_points[obj].size() - n);
  };
  for (std::size_t obj = 0; obj < gt.object_points.size(); ++obj) {
    double best_sp = 0, best_roi = 0;
    std::size_t which = 0;
    for (std::size_t c = 0; c < r.clusters.size(); ++c)
      if (const double v = iou(r.clusters[c].indices, int(obj)); v > best_sp) best_sp = v, which = c;
    for (const Roi& roi : r.rois) best_roi = std::max(best_roi, iou(roi.indices, int(obj)));
    if (best_sp == 0)
      std::printf("  object %zu (%zu px%s): no candidate region overlaps it (lost in the background)\n", obj,
                  gt.object_points[obj].size(), gt.in_range[obj] ? "" : ", out of range");
    else
      std::printf("  object %zu (%zu px%s): best region IoU %.2f (%s, %.3f x %.3f m), best ROI IoU %.2f\n", obj,
                  gt.object_points[obj].size(), gt.in_range[obj] ? "" : ", out of range", best_sp,
                  toString(r.verdicts[which]), r.shapes[which].width_m, r.shapes[which].height_m, best_roi);
  }
  for (std::size_t k = 0; k < r.rois.size(); ++k) {
    double best = 0;
    for (std::size_t obj = 0; obj < gt.object_points.size(); ++obj)
      best = std::max(best, iou(r.rois[k].indices, int(obj)));
    if (best < 0.5)
      std::printf("  wrong ROI %zu: bbox %d,%d %dx%d, %d px, %.3f x %.3f m, best IoU %.2f\n", k, r.rois[k].bbox.x,
                  r.rois[k].bbox.y, r.rois[k].bbox.width, r.rois[k].bbox.height, r.rois[k].pixel_count,
                  r.rois[k].width_m, r.rois[k].height_m, best);
  }
}

// A set of frames scored on its own: each PATH by default.
struct FrameSet {
  std::string name;
  std::vector<std::string> files;
};

// mOSD categories by file number (mOSD_README.md: learn and test sets).
struct MosdCategory {
  const char* name;
  int learn_first, learn_last, test_first, test_last;
};
constexpr MosdCategory kMosdCategories[] = {{"boxes", 0, 16, 0, 15},
                                            {"stacked_boxes", 17, 24, 16, 23},
                                            {"occluded_objects", 25, 32, 24, 30},
                                            {"cylindric_objects", 33, 44, 31, 42}};

// A ROS bag's frames are named BAG#N (N from 0) and read in order from one
// open source; PCD files are read whole (with their labels, if any).
bool isBag(const std::string& path) { return fs::path(path).extension() == ".bag"; }

class FrameLoader {
 public:
  FrameLoader(const BenchSegmentOptions& o, const std::optional<PinholeIntrinsics>& organise)
      : o_(o), organise_(organise) {}
  PcdContents load(const std::string& name) {
    const auto hash = name.rfind('#');
    if (hash == std::string::npos || !isBag(name.substr(0, hash))) return readOrganizedPcd(name, organise_);
    const std::string bag = name.substr(0, hash);
    const long index = std::stol(name.substr(hash + 1));
    if (bag != bag_ || index < next_) {  // frames are asked for in order: reopen only for another bag
      source_ = openFrameSource(bag, frameSourceOptions("", o_.topic));
      bag_ = bag, next_ = 0;
    }
    std::optional<RgbdFrame> f;
    for (; next_ <= index; ++next_) f = source_->next();
    if (!f) throw Error(name + ": the bag holds fewer frames than it said");
    PcdContents pcd;
    pcd.cloud = frameToCloud(*f);
    return pcd;
  }

 private:
  const BenchSegmentOptions& o_;
  std::optional<PinholeIntrinsics> organise_;
  std::string bag_;
  std::unique_ptr<FrameSource> source_;
  long next_ = 0;
};

std::vector<std::string> framesOf(const BenchSegmentOptions& o, const std::string& path) {
  if (!isBag(path)) return PcdFolderSource(path).files();
  std::vector<std::string> names;
  const long n = openFrameSource(path, frameSourceOptions("", o.topic))->size();
  for (long i = 0; i < n; ++i) names.push_back(path + "#" + std::to_string(i));
  if (names.empty()) throw Error(path + ": holds no frames");
  return names;
}

std::vector<FrameSet> frameSets(const BenchSegmentOptions& o) {
  std::vector<FrameSet> by_path;
  std::vector<std::string> all;
  for (const auto& p : o.paths) {
    const std::vector<std::string> files = framesOf(o, p);
    std::string name = p;
    for (const FrameSet& s : by_path)
      if (s.name == p) name = p + "#" + std::to_string(by_path.size() + 1);  // the same PATH twice
    by_path.push_back({name, files});
    all.insert(all.end(), files.begin(), files.end());
  }
  if (o.split_mosd) {
    std::vector<FrameSet> sets;
    for (const MosdCategory& c : kMosdCategories) sets.push_back({c.name, {}});
    static const std::regex name_re(R"((learn|test)(\d+)\.pcd)");
    for (const std::string& f : all) {
      const std::string base = fs::path(f).filename().string();
      std::smatch m;
      if (!std::regex_match(base, m, name_re))
        throw Error("--split-mosd: " + f + " is not an mOSD frame (learnN.pcd or testN.pcd)");
      const bool learn = m[1] == "learn";
      const int n = std::stoi(m[2]);
      auto it = std::find_if(std::begin(kMosdCategories), std::end(kMosdCategories), [&](const MosdCategory& c) {
        return learn ? n >= c.learn_first && n <= c.learn_last : n >= c.test_first && n <= c.test_last;
      });
      if (it == std::end(kMosdCategories)) throw Error("--split-mosd: " + f + ": no mOSD category has this number");
      sets[std::size_t(it - std::begin(kMosdCategories))].files.push_back(f);
    }
    sets.erase(std::remove_if(sets.begin(), sets.end(), [](const FrameSet& s) { return s.files.empty(); }), sets.end());
    return sets;
  }
  if (o.sets.empty()) return by_path;
  // --sets NAME=GLOB[+GLOB...]: globs match file names; every file in one set.
  std::vector<FrameSet> sets;
  std::vector<std::vector<std::string>> globs;
  for (const std::string& spec : o.sets) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw Error("--sets: '" + spec + "': expected NAME=GLOB[+GLOB...]");
    const std::string name = spec.substr(0, eq);
    for (const FrameSet& s : sets)
      if (s.name == name) throw Error("--sets: set name '" + name + "' given twice");
    std::vector<std::string> g;
    std::stringstream ss(spec.substr(eq + 1));
    for (std::string item; std::getline(ss, item, '+');) {
      if (item.empty()) throw Error("--sets: '" + spec + "': empty glob");
      g.push_back(item);
    }
    sets.push_back({name, {}});
    globs.push_back(std::move(g));
  }
  for (const std::string& f : all) {
    const std::string base = fs::path(f).filename().string();
    int in = -1;
    for (std::size_t k = 0; k < sets.size(); ++k)
      for (const std::string& g : globs[k])
        if (fnmatch(g.c_str(), base.c_str(), 0) == 0) {
          if (in >= 0 && in != int(k))
            throw Error("--sets: " + f + " is in two sets, '" + sets[std::size_t(in)].name + "' and '" + sets[k].name +
                        "'");
          in = int(k);
        }
    if (in < 0) throw Error("--sets: " + f + " is in no set");
    sets[std::size_t(in)].files.push_back(f);
  }
  for (const FrameSet& s : sets)
    if (s.files.empty()) throw Error("--sets: set '" + s.name + "' matches no file");
  return sets;
}

// Times and scores of one method over some frames.
struct Tally {
  std::vector<double> ms;
  Score score;
};

// ... over all frames and per set.
struct Tallies {
  Tally all;
  std::vector<Tally> sets;
  void time(std::size_t set, double ms) {
    all.ms.push_back(ms);
    sets[set].ms.push_back(ms);
  }
  void score(std::size_t set, const GroundTruth& gt, const std::vector<const pcl::Indices*>& rois) {
    all.score.add(gt, rois);
    sets[set].score.add(gt, rois);
  }
};

struct Variant {
  std::string name;
  RoiParams params;
  RoiExtractor extractor;
  std::vector<RoiStageTimes> times;  // every run
  Tallies t;
  std::vector<double> stage(double RoiStageTimes::*ms) const {
    std::vector<double> v;
    for (const RoiStageTimes& st : times) v.push_back(st.*ms);
    return v;
  }
};

// A PCL peer: its clusters go through our size filter, like our regions (t);
// `segments` scores all its clusters before that filter.
struct Peer {
  std::string id, name, label;
  std::function<std::vector<pcl::PointIndices>(const Cloud::ConstPtr&)> segment;
  Tallies t;
  Tallies segments;  // scores only: the clusters are timed in t
};

std::vector<Peer> choosePeers(const BenchSegmentOptions& o) {
  std::vector<Peer> peers;
  if (o.no_peer) return peers;
  std::set<std::string> seen;
  for (const std::string& id : o.peers) {
    if (id == "none") {
      if (o.peers.size() > 1) throw Error("--peers: 'none' cannot be combined with other peers");
      return peers;
    }
    if (!seen.insert(id).second) throw Error("--peers: peer '" + id + "' given twice");
    if (id == "organised")
      peers.push_back(
          {id,
           "PCL IntegralImageNormalEstimation + OrganizedMultiPlaneSegmentation + EuclideanClusterComparator",
           "PCL organised peer",
           [f = pclPeers().organised](const Cloud::ConstPtr& c) { return f(c, PclPeerParams{}); },
           {},
           {}});
    else if (id == "lccp")  // example_lccp_segmentation's defaults
      peers.push_back({id,
                       "PCL SupervoxelClustering + LCCPSegmentation (PCL example's defaults)",
                       "PCL LCCP peer",
                       [f = pclPeers().lccp](const Cloud::ConstPtr& c) { return f(c, LccpPeerParams{}); },
                       {},
                       {}});
    else if (id == "lccp_ec_sc")  // the example with -ec -sc -tvoxel -smooth 3 (pcl_peer.h)
      peers.push_back({id,
                       "PCL SupervoxelClustering + LCCPSegmentation (extended convexity, sanity criterion, "
                       "single-camera voxels, segments under 3 supervoxels merged)",
                       "PCL LCCP ec+sc peer",
                       [f = pclPeers().lccp](const Cloud::ConstPtr& c) { return f(c, lccpExtendedParams()); },
                       {},
                       {}});
    else
      throw Error("--peers: unknown peer '" + id + "' (known: organised, lccp, lccp_ec_sc, none)");
  }
  return peers;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json metrics(const Tally& t) {
  return {{"median_ms", num(percentile(t.ms, 0.5))},
          {"p90_ms", num(percentile(t.ms, 0.9))},
          {"recall", num(t.score.recall())},
          {"precision", num(t.score.precision())},
          {"found", t.score.found},
          {"objects", t.score.objects},
          {"rois", t.score.rois},
          {"correct", t.score.correct}};
}

// A peer's scores before the size filter: every segment it returns.
nlohmann::json segmentsMetrics(const Score& s) {
  return {{"recall", num(s.recall())}, {"precision", num(s.precision())},
          {"found", s.found},          {"objects", s.objects},
          {"segments", s.rois},        {"correct", s.correct}};
}

// A peer's figures on some frames: after our size filter, and "segments" before it.
nlohmann::json peerMetrics(const Tally& t, const Tally& segments) {
  nlohmann::json j = metrics(t);
  j["segments"] = segmentsMetrics(segments.score);
  return j;
}

// A method's tally on one set, or on all frames (nullopt).
using SetIndex = std::optional<std::size_t>;
const Tally& tallyOn(const Tallies& t, SetIndex set) { return set ? t.sets[*set] : t.all; }

// The strongest peer on some frames: the highest recall after the size filter
// (the headline figure), ties to the higher precision; nullptr without scores.
const Peer* strongestPeer(const std::vector<Peer>& peers, SetIndex set) {
  const Peer* best = nullptr;
  for (const Peer& p : peers) {
    const Score& s = tallyOn(p.t, set).score;
    if (!std::isfinite(s.recall())) continue;
    const Score* b = best ? &tallyOn(best->t, set).score : nullptr;
    if (!b || s.recall() > b->recall() || (s.recall() == b->recall() && s.precision() > b->precision())) best = &p;
  }
  return best;
}

// {id, recall, ours_minus_peer_recall} of the strongest peer, or null.
nlohmann::json strongestJson(const std::vector<Peer>& peers, const Tallies& ours, SetIndex set) {
  const Peer* best = strongestPeer(peers, set);
  if (!best) return nullptr;
  const double r = tallyOn(best->t, set).score.recall();
  return {{"id", best->id}, {"recall", num(r)}, {"ours_minus_peer_recall", num(tallyOn(ours, set).score.recall() - r)}};
}

// Frames, and the methods timed and scored on them.
struct Bench {
  std::vector<FrameSet> sets;
  std::vector<std::pair<std::string, std::size_t>> files;  // file, set
  std::vector<Variant> variants;                           // ours: configured, then fixed thresholds
  std::vector<Peer> peers;
  bool labelled = false;
  const Peer* organised() const {
    for (const Peer& p : peers)
      if (p.id == "organised") return &p;
    return nullptr;
  }
};

void timeVariants(const BenchSegmentOptions& o, const std::string& file, std::size_t set, const PcdContents& pcd,
                  const std::optional<GroundTruth>& gt, std::vector<Variant>& variants) {
  for (Variant& var : variants) {
    RoiExtractor& ex = var.extractor;
    RoiResult r;
    for (int rep = 0; rep < o.repeats; ++rep) {
      r = {};  // let go of the last result so the extractor reuses its buffers
      r = ex.extract(pcd.cloud, std::nullopt);
      var.t.time(set, r.times.total_ms);
      var.times.push_back(r.times);
    }
    if (!pcd.labels.empty()) {
      std::vector<const pcl::Indices*> rois;
      for (const Roi& roi : r.rois) rois.push_back(&roi.indices);
      var.t.score(set, *gt, rois);
      if (o.verbose && &var == &variants[0]) explain(file, *gt, r);
    }
  }
}

void timePeers(const BenchSegmentOptions& o, const std::string& file, std::size_t set, const PcdContents& pcd,
               const std::optional<GroundTruth>& gt, const RoiExtractor& ex, std::vector<Peer>& peers) {
  for (Peer& peer : peers) {
    RoiResult peer_result;  // clusters, verdicts and ROIs of the last repeat, for explain()
    std::vector<Roi>& peer_rois = peer_result.rois;
    CylinderSizeFilter<PointT> size;             // the same size filter on the peer's clusters
    for (int rep = 0; rep < o.repeats; ++rep) {  // timed like ours: every repeat counts
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<pcl::PointIndices>& clusters = peer_result.clusters = peer.segment(pcd.cloud);
      size.setInputCloud(pcd.cloud);
      size.setClusters(clusters);
      size.setBounds(ex.bounds());
      size.filter(peer_rois);
      peer.t.time(set, msSince(t0));
      if (std::getenv("VSGRASP_BENCH_TRACE"))
        std::fprintf(stderr, "%s %s %.1f ms\n", peer.id.c_str(), file.c_str(), peer.t.all.ms.back());
    }
    if (!pcd.labels.empty()) {
      std::vector<const pcl::Indices*> rois, segments;
      for (const Roi& roi : peer_rois) rois.push_back(&roi.indices);
      for (const pcl::PointIndices& c : peer_result.clusters) segments.push_back(&c.indices);
      peer.t.score(set, *gt, rois);
      peer.segments.score(set, *gt, segments);
      if (o.verbose) {
        peer_result.verdicts = size.getVerdicts();
        peer_result.shapes = size.getShapes();
        std::printf("%s: ", peer.label.c_str());
        explain(file, *gt, peer_result);
      }
    }
  }
}

nlohmann::json summaryJson(const BenchSegmentOptions& o, const Bench& b) {
  const std::vector<FrameSet>& sets = b.sets;
  const std::vector<Peer>& peers = b.peers;
  const Variant& main = b.variants[0];
  const Variant& f = b.variants[1];
  const Peer* organised = b.organised();
  const std::size_t frames = b.files.size();
  const bool labelled = b.labelled;
  const double main_median = percentile(main.t.all.ms, 0.5);
  const double speedup = organised ? percentile(organised->t.all.ms, 0.5) / main_median : NAN;
  nlohmann::json j = {{"frames", frames},
                      {"repeats", o.repeats},
                      {"threads", 1},
                      {"threshold_mode", toString(main.params.edges.mode)},
                      {"median_ms", main_median},
                      {"p90_ms", percentile(main.t.all.ms, 0.9)},
                      {"recall", num(main.t.all.score.recall())},
                      {"precision", num(main.t.all.score.precision())},
                      {"speedup_vs_peer", num(speedup)}};
  j["stages"] = nlohmann::json::object();
  for (const RoiStage& st : kRoiStages) {
    const std::vector<double> v = main.stage(st.ms);
    j["stages"][st.key] = {{"median_ms", percentile(v, 0.5)}, {"p90_ms", percentile(v, 0.9)}};
  }
  if (labelled)
    j["objects"] = {{"in_size_range", main.t.all.score.objects},
                    {"total", main.t.all.score.objects_total},
                    {"found", main.t.all.score.found},
                    {"rois", main.t.all.score.rois},
                    {"correct_rois", main.t.all.score.correct}};
  j["fixed_thresholds"] = {{"median_ms", percentile(f.t.all.ms, 0.5)},
                           {"p90_ms", percentile(f.t.all.ms, 0.9)},
                           {"recall", num(f.t.all.score.recall())},
                           {"precision", num(f.t.all.score.precision())}};
  if (organised)
    j["peer"] = {{"name", organised->name},
                 {"median_ms", percentile(organised->t.all.ms, 0.5)},
                 {"p90_ms", percentile(organised->t.all.ms, 0.9)},
                 {"recall", num(organised->t.all.score.recall())},
                 {"precision", num(organised->t.all.score.precision())}};
  // per_set.NAME = {frames, ours, fixed_thresholds, <peer id>..., strongest_peer},
  // each method {median_ms, p90_ms, recall, precision, found, objects, rois,
  // correct}, a peer's also segments {recall, precision, found, objects,
  // segments, correct} over all its segments before the size filter.
  j["per_set"] = nlohmann::json::object();
  for (std::size_t k = 0; k < sets.size(); ++k) {
    nlohmann::json& s = j["per_set"][sets[k].name];
    s["frames"] = sets[k].files.size();
    s["ours"] = metrics(main.t.sets[k]);
    s["fixed_thresholds"] = metrics(f.t.sets[k]);
    for (const Peer& p : peers) s[p.id] = peerMetrics(p.t.sets[k], p.segments.sets[k]);
    s["strongest_peer"] = strongestJson(peers, main.t, k);
  }
  j["strongest_peer"] = strongestJson(peers, main.t, std::nullopt);
  j["peers"] = nlohmann::json::object();
  for (const Peer& p : peers) {
    nlohmann::json& pj = j["peers"][p.id];
    pj = peerMetrics(p.t.all, p.segments.all);
    pj["name"] = p.name;
    pj["speedup"] = num(percentile(p.t.all.ms, 0.5) / main_median);
    pj["per_set"] = nlohmann::json::object();
    for (std::size_t k = 0; k < sets.size(); ++k)
      pj["per_set"][sets[k].name] = peerMetrics(p.t.sets[k], p.segments.sets[k]);
  }
  return j;
}

// "method  median  p90  recall  precision (found/objects, correct/ROIs)".
void printMethodLine(const std::string& name, const Tally& t) {
  const Score& s = t.score;
  std::printf("%-22s %10.2f %10.2f   recall %5.1f %%  precision %5.1f %%  (%d/%d objects, %d/%d ROIs)\n", name.c_str(),
              percentile(t.ms, 0.5), percentile(t.ms, 0.9), 100 * s.recall(), 100 * s.precision(), s.found, s.objects,
              s.correct, s.rois);
}

// Each peer's line, then on labelled frames the same scores over all its
// segments before the size filter, and the strongest peer with ours minus its recall.
void printPeerLines(const std::vector<Peer>& peers, const Tallies& ours, bool labelled, SetIndex set) {
  for (const Peer& p : peers) {
    printMethodLine(p.label, tallyOn(p.t, set));
    if (!labelled) continue;
    const Score& s = tallyOn(p.segments, set).score;
    std::printf("%-44s   recall %5.1f %%  precision %5.1f %%  (%d/%d objects, %d/%d segments)\n",
                "  all segments, before the size filter", 100 * s.recall(), 100 * s.precision(), s.found, s.objects,
                s.correct, s.rois);
  }
  if (const Peer* best = labelled ? strongestPeer(peers, set) : nullptr)
    std::printf("strongest peer (recall after the size filter): %s; ours minus it: %+.1f points of recall\n",
                best->label.c_str(), 100 * (tallyOn(ours, set).score.recall() - tallyOn(best->t, set).score.recall()));
}

void printSummary(const BenchSegmentOptions& o, const Bench& b) {
  const std::vector<FrameSet>& sets = b.sets;
  const std::vector<Peer>& peers = b.peers;
  const Variant& main = b.variants[0];
  const Variant& f = b.variants[1];
  const Peer* organised = b.organised();
  const double main_median = percentile(main.t.all.ms, 0.5);
  const double speedup = organised ? percentile(organised->t.all.ms, 0.5) / main_median : NAN;
  const std::size_t frames = b.files.size();
  const bool labelled = b.labelled;
  const std::string ours = "ours " + std::string(toString(main.params.edges.mode));
  if (sets.size() > 1)
    for (std::size_t k = 0; k < sets.size(); ++k) {
      std::printf("set %s: %zu frames x %d repeats\n", sets[k].name.c_str(), sets[k].files.size(), o.repeats);
      std::printf("%-22s %10s %10s\n", "method", "median ms", "p90 ms");
      printMethodLine(ours, main.t.sets[k]);
      printMethodLine("ours fixed (paper)", f.t.sets[k]);
      printPeerLines(peers, main.t, labelled, k);
      std::printf("\n");
    }
  std::printf("ROI pipeline on %zu frames x %d repeats, one thread%s\n", frames, o.repeats,
              sets.size() > 1 ? " (all sets)" : "");
  std::printf("%-22s %10s %10s\n", "stage", "median ms", "p90 ms");
  for (const RoiStage& st : kRoiStages) {
    const std::vector<double> v = main.stage(st.ms);
    std::printf("%-22s %10.2f %10.2f\n", st.label, percentile(v, 0.5), percentile(v, 0.9));
  }
  std::printf("%-22s %10.2f %10.2f\n", "total", percentile(main.t.all.ms, 0.5), percentile(main.t.all.ms, 0.9));
  std::printf("\n%-22s %10s %10s\n", "method", "median ms", "p90 ms");
  printMethodLine(ours, main.t.all);
  printMethodLine("ours fixed (paper)", f.t.all);
  printPeerLines(peers, main.t, labelled, std::nullopt);
  if (organised) std::printf("speed-up vs peer: %.1fx (median)\n", speedup);
  for (const Peer& p : peers)
    if (&p != organised)
      std::printf("speed-up vs %s: %.1fx (median)\n", p.label.c_str(), percentile(p.t.all.ms, 0.5) / main_median);
  if (labelled)
    std::printf("objects counted for recall: %d of %d (those inside the configured size bounds)\n",
                main.t.all.score.objects, main.t.all.score.objects_total);
}

void runBenchSegment(const BenchSegmentOptions& o) {
  cv::setNumThreads(1);  // one thread, as the targets say
  // Keep freed memory in the heap: otherwise glibc returns large blocks to the
  // kernel and every frame pays fresh page faults at random (the peer's
  // integral images vary 50-220 ms per call from that alone on this VM).
  // Both methods then run in their steady state.
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1024 << 20);
  const std::optional<PinholeIntrinsics> organise = organiseIntrinsics(o.organise);
  Bench b;
  b.peers = choosePeers(o);  // before any frame: bad names fail fast
  b.sets = frameSets(o);
  for (std::size_t k = 0; k < b.sets.size(); ++k)
    for (const std::string& f : b.sets[k].files) b.files.emplace_back(f, k);
  const RoiParams configured = loadRoiParams(o.config_dir + "/perception.yaml", o.camera_profile);
  b.variants.push_back({"configured", configured, RoiExtractor(configured), {}, {}});
  RoiParams fixed = configured;  // the paper's fixed thresholds, same values at 1 m
  fixed.edges.mode = DepthEdgeParams::Mode::Fixed;
  b.variants.push_back({"fixed_thresholds", fixed, RoiExtractor(fixed), {}, {}});
  for (Variant& v : b.variants) v.t.sets.resize(b.sets.size());
  for (Peer& p : b.peers) p.t.sets.resize(b.sets.size()), p.segments.sets.resize(b.sets.size());
  FrameLoader loader(o, organise);
  for (const auto& [file, set] : b.files) {
    const PcdContents pcd = loader.load(file);
    if (pcd.organised) reportOrganised(file, *pcd.organised, *organise);
    b.labelled = b.labelled || !pcd.labels.empty();
    // Every method is scored against the same truth: the variants differ in
    // their edge thresholds only, so their size bounds are the configured ones.
    const std::optional<GroundTruth> gt =
        pcd.labels.empty() ? std::nullopt
                           : std::optional<GroundTruth>(groundTruth(pcd, b.variants[0].extractor.bounds()));
    timeVariants(o, file, set, pcd, gt, b.variants);
    timePeers(o, file, set, pcd, gt, b.variants[0].extractor, b.peers);
  }
  if (o.json) {
    printJson(summaryJson(o, b));
    return;
  }
  printSummary(o, b);
}

}  // namespace

const CommandRegistration kBenchSegmentCommand{
    {"bench segment", "ROI pipeline time per stage; recall/precision on labelled PCD per set; PCL peers",
     kConfigDir | kRoiFrameSource | kJson, "print one JSON object"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<BenchSegmentOptions>();
      cmd->add_option("PATH", o->paths, "PCD files or folders, or ROS bags (see --topic)")->required();
      cmd->add_option("--repeats", o->repeats, "runs per frame")->check(CLI::Range(1, 100))->capture_default_str();
      auto* no_peer = cmd->add_flag("--no-peer", o->no_peer, "skip PCL's segmentations (= --peers none)");
      cmd->add_option(
             "--peers", o->peers,
             "PCL peers to run: organised, lccp (PCL example's defaults), lccp_ec_sc (the example with -ec -sc "
             "-tvoxel -smooth 3: extended convexity, sanity criterion), or none")
          ->delimiter(',')
          ->excludes(no_peer)
          ->capture_default_str();
      auto* split = cmd->add_flag(
          "--split-mosd", o->split_mosd,
          "sets = mOSD categories by file number (boxes, stacked_boxes, occluded_objects, cylindric_objects)");
      cmd->add_option("--sets", o->sets,
                      "sets NAME=GLOB[+GLOB...] over the file names of all PATHs (default: each PATH)")
          ->delimiter(',')
          ->excludes(split);
      cmd->add_flag("--verbose", o->verbose, "per object: best superpixel and ROI IoU");
      cmd->callback([o] { runBenchSegment(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
