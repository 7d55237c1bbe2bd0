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
  FeatureSet features;       // keypoints in the source frame's pixel coordinates
  cv::Size roi_size_px;      // the ROI's bounding box size
  float width_m = 0, height_m = 0;  // the ROI's metric size
  double stamp_s = 0;
  std::string source;        // frame it came from
};

struct ReferenceDatabase {
  static constexpr std::uint32_t kVersion = 1;
  std::string object;
  FeatureParams feature_params;
  std::vector<Reference> references;

  // Versioned binary file with a checksum; written atomically. Throws
  // vsgrasp::Error naming the file on I/O errors, a wrong magic or version,
  // truncation or a checksum mismatch.
  void save(const std::string& path) const;
  static ReferenceDatabase load(const std::string& path);
};

struct DatabaseParams {
  enum class Mode { Probabilistic, All } mode = Mode::Probabilistic;
  int subset_size = 5;             // K: random draws per frame
  double min_weight_factor = 0.1;  // m = this / n
  double max_weight_factor = 20;   // M = min(1, this / n)
  double gain_success = 0.3;       // Gs
  double gain_failure = 0.04;      // Gf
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
