#include "vsgrasp/perception/position_filter.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void PositionFilterParams::validate() const {
  if (capacity < 1) throw Error("position filter: capacity (l) must be >= 1, got " + std::to_string(capacity));
  if (rejected < 0 || rejected >= capacity)
    throw Error("position filter: rejected (j) must be in [0, l - 1], got " + std::to_string(rejected));
  if (!(alpha > 0)) throw Error("position filter: alpha must be positive, got " + std::to_string(alpha));
  if (!(max_q > 0)) throw Error("position filter: max_q must be positive, got " + std::to_string(max_q));
  if (min_entries < 1 || min_entries > capacity - rejected)
    throw Error("position filter: min_entries must be in [1, l - j], got " + std::to_string(min_entries));
  if (!(min_age_s > 0)) throw Error("position filter: min_age_s must be positive, got " + std::to_string(min_age_s));
}

PositionFilterParams parsePositionFilterParams(const ConfigNode& f) {
  PositionFilterParams p;
  p.capacity = f.integer("capacity", 1, 10000);
  p.rejected = f.integer("rejected", 0, 9999);
  p.alpha = f.number("alpha", 1e-9, 1e9);
  p.max_q = f.number("max_q", 1e-12, 1e9);
  p.min_entries = f.integer("min_entries", 1, 10000);
  p.min_age_s = f.number("min_age_s", 1e-6, 10.0);
  try {
    p.validate();
  } catch (const Error& e) {
    f.fail("rejected", e.what());
  }
  f.rejectUnknownKeys();
  return p;
}

PositionFilter::PositionFilter(const PositionFilterParams& p) : p_(p) { p_.validate(); }

void PositionFilter::add(const ObjectDetection& d) {
  entries_.push_back(d);
  while (int(entries_.size()) > p_.capacity) entries_.pop_front();
}

namespace {
double age(const ObjectDetection& e, double T, double min_age) { return std::max(T - e.t, min_age); }
}  // namespace

Eigen::Vector3d PositionFilter::E(const std::vector<ObjectDetection>& F, double T, double min_age) {
  Eigen::Vector3d num = Eigen::Vector3d::Zero();
  double den = 0;
  for (const auto& e : F) {
    const double b = e.q / age(e, T, min_age);
    num += e.h * b;
    den += b;
  }
  return den > 0 ? Eigen::Vector3d(num / den) : Eigen::Vector3d::Zero();
}

double PositionFilter::Q(const std::vector<ObjectDetection>& F, double T, double alpha, double min_age) {
  if (F.empty()) return 0;
  const Eigen::Vector3d est = E(F, T, min_age);
  double spread = 0, den = 0, recency = 0;
  for (const auto& e : F) {
    const double a = age(e, T, min_age), b = e.q / a;
    spread += (est - e.h).norm() * b;
    den += b;
    recency += 1.0 / a;
  }
  return den > 0 ? spread / den * recency / alpha : 0;
}

std::optional<PositionEstimate> PositionFilter::estimate(double T) const {
  if (entries_.empty()) return std::nullopt;
  std::vector<ObjectDetection> F(entries_.begin(), entries_.end());
  // Rank entries by Q(F \ e_i), drop the j with the lowest (only while more
  // than one entry would remain).
  const int j = std::min<int>(p_.rejected, int(F.size()) - 1);
  if (j > 0) {
    std::vector<std::pair<double, std::size_t>> rank;
    for (std::size_t i = 0; i < F.size(); ++i) {
      std::vector<ObjectDetection> without;
      without.reserve(F.size() - 1);
      for (std::size_t k = 0; k < F.size(); ++k)
        if (k != i) without.push_back(F[k]);
      rank.push_back({Q(without, T, p_.alpha, p_.min_age_s), i});
    }
    std::sort(rank.begin(), rank.end());
    std::vector<bool> drop(F.size(), false);
    for (int k = 0; k < j; ++k) drop[rank[k].second] = true;
    std::vector<ObjectDetection> kept;
    for (std::size_t i = 0; i < F.size(); ++i)
      if (!drop[i]) kept.push_back(F[i]);
    F.swap(kept);
  }
  PositionEstimate out;
  out.position = E(F, T, p_.min_age_s);
  out.q = Q(F, T, p_.alpha, p_.min_age_s);
  out.entries = int(F.size());
  // Axis: weighted mean with signs aligned to the first entry (an axis has no direction).
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  for (const auto& e : F) {
    const double b = e.q / std::max(T - e.t, p_.min_age_s);
    axis += (e.a.dot(F.front().a) < 0 ? -e.a : e.a) * b;
  }
  out.axis = axis.norm() > 0 ? Eigen::Vector3d(axis.normalized()) : F.front().a;
  out.reliable = out.entries >= p_.min_entries && out.q <= p_.max_q;
  return out;
}

}  // namespace vsgrasp
