#pragma once
// The outlier-rejecting object position filter (paper §V).
//
// Entries e_i = (h_i, q_i, t_i, a_i): position, quality (RANSAC inliers),
// time stamp, axis. At time T:
//   b_i  = q_i / (T - t_i)                                   (weight)
//   E(F) = sum h_i b_i / sum b_i                             (estimate)
//   Q(F) = [sum |E(F) - h_i| b_i / sum b_i] * [sum 1 / (T - t_i)] / alpha
// The last l entries are kept; all are ranked by Q(F \ e_i) and the j whose
// removal gives the lowest values are dropped: F' = the rest.
//
// Direction of Q: the paper calls Q a "quality", but its first factor is the
// weighted mean distance of the entries from the estimate — it grows with
// dispersion and is 0 for perfectly consistent detections (the second factor
// only scales it by how recent the entries are). So Q is an error measure:
// lower is better, removing the entry whose absence gives the *lowest* Q
// removes the worst outlier (which is what the paper's ranking does), and the
// estimate is reliable when Q(F') <= q_max (and F' holds enough entries).
// T - t_i is floored at min_age_s, so an entry from this very instant does
// not get an infinite weight (T = t_i would divide by zero).
#include <Eigen/Core>

#include <deque>
#include <optional>
#include <vector>

namespace vsgrasp {

class ConfigNode;

struct ObjectDetection {
  Eigen::Vector3d h = Eigen::Vector3d::Zero();   // object position (robot base frame), m
  double q = 0;                                  // quality index: RANSAC inliers
  double t = 0;                                  // frame time stamp, s
  Eigen::Vector3d a = Eigen::Vector3d::UnitZ();  // object axis (unit)
};

struct PositionFilterParams {
  int capacity = 10;     // l: entries kept
  int rejected = 2;      // j: entries removed as outliers
  double alpha = 100.0;  // gain in Q
  double max_q = 0.02;   // reliable when Q(F') <= this
  int min_entries = 6;   // ... and F' holds at least this many entries
  double min_age_s = 1.0 / 30.0;
  void validate() const;
};
PositionFilterParams parsePositionFilterParams(const ConfigNode& section);

struct PositionEstimate {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // E(F')
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double q = 0;     // Q(F')
  int entries = 0;  // |F'|
  bool reliable = false;
};

class PositionFilter {
 public:
  explicit PositionFilter(const PositionFilterParams& p);
  void add(const ObjectDetection& d);  // keeps the last l
  void clear() { entries_.clear(); }
  std::size_t size() const { return entries_.size(); }
  // F' at time T; nullopt when the filter is empty.
  std::optional<PositionEstimate> estimate(double T) const;

  // The paper's formulas on any set of entries (exposed for tests).
  static Eigen::Vector3d E(const std::vector<ObjectDetection>& F, double T, double min_age_s);
  static double Q(const std::vector<ObjectDetection>& F, double T, double alpha, double min_age_s);

 private:
  PositionFilterParams p_;
  std::deque<ObjectDetection> entries_;
};

}  // namespace vsgrasp
