#pragma once
// The probabilistic database of references (paper §IV).
//
// A reference is the features computed in one ROI of one RGB-D frame of a
// known object. Each frame, up to K references are picked at random with
// probability given by their weights, matched, and the weights are updated:
//   matched by at least one ROI:  z = w + Gs (M - w)
//   picked, matched by none:      z = w - Gf (w - m)
//   not picked:                   z = w
// then normalised with delta = 1 - sum z:
//   delta > 0:  w' = z + (u / U) delta,  u = M - w, U = sum u
//   otherwise:  w' = z + (v / V) delta,  v = w - m, V = sum v
// keeping sum w = 1 and m <= w <= M. The paper's normalisation keeps the
// bounds while delta is small next to U or V; when it is not (say most of a
// small database matched at once) the result is clipped to [m, M] and the
// excess spread over the references not at a bound, so both invariants hold
// exactly.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "vsgrasp/perception/feature_matcher.h"
#include "vsgrasp/perception/features.h"

namespace vsgrasp {

class ConfigNode;

struct Reference {
  FeatureSet features;              // keypoints in the source frame's pixel coordinates
  cv::Size roi_size_px;             // the ROI's bounding box size
  float width_m = 0, height_m = 0;  // the ROI's metric size
  double stamp_s = 0;
  std::string source;  // frame it came from
  std::string object;  // the object it shows (empty: the database's `object`)
};

// The paper's database holds the references of several objects (50 frames of each
// of five); the task's user names the one to grasp. Version 2 labels each
// reference with its object; version 1 files (one object) are still read.
// Version 3 records whether SURF upsampled (FeatureParams::upsample); older
// files read as not upsampled, which is how they were made. The detector
// computes a frame's features with the database's parameters, never the
// config's, so query and references are always made the same way.
struct ReferenceDatabase {
  static constexpr std::uint32_t kVersion = 3;
  std::string object;  // the object of references without a label of their own (version 1: of all)
  FeatureParams feature_params;
  std::vector<Reference> references;

  const std::string& objectOf(const Reference& r) const { return r.object.empty() ? object : r.object; }
  std::vector<std::string> objects() const;            // the objects with references, in order of first appearance
  std::size_t count(const std::string& object) const;  // references of `object`
  // Appends `other`'s references, each labelled with its object. Throws when the
  // feature parameters differ (their descriptors would not match ours).
  void add(const ReferenceDatabase& other);

  // Versioned binary file with a checksum; written atomically. Throws
  // vsgrasp::Error naming the file on I/O errors, a wrong magic or version,
  // truncation or a checksum mismatch.
  // `version` 1 writes the old single-object format (refused when references of
  // other objects are in), 2 the format without `upsample` (refused when it is
  // true), for older readers.
  void save(const std::string& path, std::uint32_t version = kVersion) const;
  static ReferenceDatabase load(const std::string& path);
};

struct DatabaseParams {
  enum class Mode { Probabilistic, All } mode = Mode::Probabilistic;
  int subset_size = 5;                // K: random draws per frame
  double min_weight_factor = 0.1;     // m = this / n
  double max_weight_factor = 20;      // M = min(1, this / n)
  double gain_success = 0.3;          // Gs
  double gain_failure = 0.04;         // Gf
  bool compete_other_objects = true;  // an ROI matching another object as well as the target is that object
  // Detections an ROI gives per frame: one per drawn reference it matches (ours), or
  // only its best match, the most inliers (the paper: one position-filter entry per ROI).
  enum class PerRoi { EveryReference, BestReference } detections_per_roi = PerRoi::EveryReference;
  void validate() const;
};
DatabaseParams parseDatabaseParams(const ConfigNode& section);

class ReferenceWeights {
 public:
  // Uniform weights 1/n with bounds m = min_factor / n, M = min(1, max_factor / n).
  ReferenceWeights(std::size_t n, const DatabaseParams& p);
  void reset();  // uniform again: every task starts without memory (the paper)
  // K uniform numbers over the cumulative weights; each reference at most
  // once, so fewer than K may come back. Sorted indices.
  std::vector<int> pick(int K, std::mt19937_64& rng) const;
  // matched[i] says whether picked[i] matched at least one ROI.
  void update(const std::vector<int>& picked, const std::vector<bool>& matched);

  const std::vector<double>& weights() const { return w_; }
  double minWeight() const { return m_; }
  double maxWeight() const { return M_; }

 private:
  std::vector<double> w_;
  double m_, M_, gs_, gf_;
};

}  // namespace vsgrasp
