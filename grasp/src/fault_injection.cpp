#include "vsgrasp/grasp/fault_injection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/fnv1a.h"
#include "vsgrasp/grasp/grasp_task.h"

namespace vsgrasp {

namespace {

constexpr double kNever = -1e300;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// What each fault takes: its values' names, ranges and defaults (the first is required).
struct Param {
  const char* name;
  double lo, hi;
  bool lo_open, hi_open;
  double fallback;
};
struct FaultSyntax {
  const char* name;
  std::vector<Param> params;
};

const Param kP{"probability", 0, 1, false, false, 0};
Param duration(double d) { return {"duration (s)", 0, 3600, false, false, d}; }

const std::vector<FaultSyntax>& syntax() {
  static const std::vector<FaultSyntax> s = {
      {"drop", {kP, duration(0)}},
      {"freeze", {kP, duration(1.0)}},
      {"late", {kP, {"lateness (s)", 0, 10, true, false, 0.5}, duration(0)}},
      {"nan", {kP, duration(0)}},
      {"nan_patch", {kP, {"radius (m)", 0, 1, true, false, 0.06}, duration(0)}},
      {"pan_tilt_stall", {kP, {"stall (s)", 0, 3600, true, false, 2.0}}},
      {"arm_short", {kP, {"fraction of the way", 0, 1, true, true, 0.5}}},
      {"arm_late", {kP, {"delay (s)", 0, 3600, true, false, 0.5}}},
      {"camera_dies", {{"time (s)", 0, 1e9, false, false, 0}}},
      {"arm_fails", {{"time (s)", 0, 1e9, false, false, 0}}},
  };
  return s;
}

std::string names() {
  std::string n;
  for (const FaultSyntax& f : syntax()) n += (n.empty() ? "" : ", ") + std::string(f.name);
  return n;
}

std::string formatNumber(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

double parseNumber(const std::string& text, const std::string& item, const Param& p) {
  const std::string t = trimmed(text);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size() || !std::isfinite(v))
    throw Error("faults: '" + item + "': " + p.name + " '" + t + "' is not a number");
  const bool below = p.lo_open ? v <= p.lo : v < p.lo, above = p.hi_open ? v >= p.hi : v > p.hi;
  if (below || above)
    throw Error("faults: '" + item + "': " + p.name + " " + t + " outside " + (p.lo_open ? "(" : "[") +
                formatNumber(p.lo) + ", " + formatNumber(p.hi) + (p.hi_open ? ")" : "]"));
  return v;
}

}  // namespace

bool FaultSpec::empty() const {
  return !drop.on() && !freeze.on() && !late.on() && !nan.on() && !nan_patch.on() && !pan_tilt_stall.on() &&
         arm_short_p <= 0 && arm_late_p <= 0 && camera_dies_s < 0 && arm_fails_s < 0;
}

FaultSpec parseFaultSpec(const std::string& text) {
  FaultSpec s;
  const std::string all = trimmed(text);
  if (all.empty() || all == "none") return s;
  std::set<std::string> seen;
  for (const std::string& raw : split(all, ',')) {
    const std::string item = trimmed(raw);
    if (item.empty()) throw Error("faults: '" + text + "': an empty item (two commas, or one at an end)");
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw Error("faults: '" + item + "': expected NAME=VALUE[:VALUE...] (NAME one of " + names() + ")");
    const std::string name = trimmed(item.substr(0, eq));
    const auto it =
        std::find_if(syntax().begin(), syntax().end(), [&](const FaultSyntax& f) { return name == f.name; });
    if (it == syntax().end())
      throw Error("faults: '" + item + "': unknown fault '" + name + "' (known: " + names() + ")");
    if (!seen.insert(name).second) throw Error("faults: '" + name + "' is given twice");
    const std::vector<std::string> parts = split(item.substr(eq + 1), ':');
    if (parts.size() > it->params.size())
      throw Error("faults: '" + item + "': " + name + " takes at most " + std::to_string(it->params.size()) +
                  " value(s)");
    std::vector<double> v;
    for (std::size_t i = 0; i < it->params.size(); ++i)
      v.push_back(i < parts.size() ? parseNumber(parts[i], item, it->params[i]) : it->params[i].fallback);
    if (name == "drop")
      s.drop = {v[0], v[1]};
    else if (name == "freeze")
      s.freeze = {v[0], v[1]};
    else if (name == "late")
      s.late = {v[0], v[2]}, s.late_by_s = v[1];
    else if (name == "nan")
      s.nan = {v[0], v[1]};
    else if (name == "nan_patch")
      s.nan_patch = {v[0], v[2]}, s.nan_patch_radius_m = v[1];
    else if (name == "pan_tilt_stall")
      s.pan_tilt_stall = {v[0], v[1]};
    else if (name == "arm_short")
      s.arm_short_p = v[0], s.arm_short_fraction = v[1];
    else if (name == "arm_late")
      s.arm_late_p = v[0], s.arm_late_s = v[1];
    else if (name == "camera_dies")
      s.camera_dies_s = v[0];
    else if (name == "arm_fails")
      s.arm_fails_s = v[0];
  }
  return s;
}

std::string toString(const FaultSpec& s) {
  std::vector<std::string> items;
  auto add = [&](const char* name, std::initializer_list<double> values) {
    std::string t = std::string(name) + "=";
    bool first = true;
    for (double v : values) t += (first ? "" : ":") + formatNumber(v), first = false;
    items.push_back(t);
  };
  if (s.drop.on()) add("drop", {s.drop.p, s.drop.duration_s});
  if (s.freeze.on()) add("freeze", {s.freeze.p, s.freeze.duration_s});
  if (s.late.on()) add("late", {s.late.p, s.late_by_s, s.late.duration_s});
  if (s.nan.on()) add("nan", {s.nan.p, s.nan.duration_s});
  if (s.nan_patch.on()) add("nan_patch", {s.nan_patch.p, s.nan_patch_radius_m, s.nan_patch.duration_s});
  if (s.pan_tilt_stall.on()) add("pan_tilt_stall", {s.pan_tilt_stall.p, s.pan_tilt_stall.duration_s});
  if (s.arm_short_p > 0) add("arm_short", {s.arm_short_p, s.arm_short_fraction});
  if (s.arm_late_p > 0) add("arm_late", {s.arm_late_p, s.arm_late_s});
  if (s.camera_dies_s >= 0) add("camera_dies", {s.camera_dies_s});
  if (s.arm_fails_s >= 0) add("arm_fails", {s.arm_fails_s});
  std::string out;
  for (const std::string& i : items) out += (out.empty() ? "" : ",") + i;
  return out;
}

FaultCounts& FaultCounts::operator+=(const FaultCounts& o) {
  frames += o.frames, dropped += o.dropped, frozen += o.frozen, late += o.late, no_depth += o.no_depth,
      patched += o.patched;
  mount_commands += o.mount_commands, mount_stalls += o.mount_stalls, mount_commands_held += o.mount_commands_held;
  arm_commands += o.arm_commands, arm_short += o.arm_short, arm_late += o.arm_late,
      arm_late_refused += o.arm_late_refused;
  return *this;
}

FaultDraws::FaultDraws(std::uint64_t seed, const std::string& fault) : rng_(splitmix64(seed ^ fnv1a(fault))) {}

double FaultDraws::uniform() { return double(rng_() >> 11) * 0x1.0p-53; }

bool EpisodeState::step(double now_s, bool* started) {
  const double u = draws_.uniform();  // drawn whatever happens: the sequence depends on the events only
  if (started) *started = false;
  if (now_s < until_s_) return true;
  if (e_.p > 0 && u < e_.p) {
    // A frame exposed within duration_s of the first is in the episode (a margin for stamps on a grid).
    until_s_ = e_.duration_s > 0 ? now_s + e_.duration_s - 1e-9 : kNever;
    ++episodes_;
    if (started) *started = true;
    return true;
  }
  return false;
}

// ---- camera -----------------------------------------------------------------

namespace {

RgbdFrame deepCopy(const RgbdFrame& f) {
  RgbdFrame c = f;
  c.color = f.color.clone();
  c.depth = f.depth.clone();
  return c;
}

void blankDisc(cv::Mat& depth, const Eigen::Vector2d& uv, double r_px) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int y0 = std::max(0, int(std::floor(uv.y() - r_px))),
            y1 = std::min(depth.rows - 1, int(std::ceil(uv.y() + r_px)));
  const int x0 = std::max(0, int(std::floor(uv.x() - r_px))),
            x1 = std::min(depth.cols - 1, int(std::ceil(uv.x() + r_px)));
  for (int y = y0; y <= y1; ++y) {
    float* row = depth.ptr<float>(y);
    for (int x = x0; x <= x1; ++x)
      if ((x - uv.x()) * (x - uv.x()) + (y - uv.y()) * (y - uv.y()) <= r_px * r_px) row[x] = nan;
  }
}

}  // namespace

FaultyCamera::FaultyCamera(RgbdCamera& inner, const FaultSpec& spec, std::uint64_t seed, GripperLocator gripper)
    : inner_(inner),
      spec_(spec),
      gripper_(std::move(gripper)),
      drop_(spec.drop, seed, "drop"),
      freeze_(spec.freeze, seed, "freeze"),
      late_(spec.late, seed, "late"),
      nan_(spec.nan, seed, "nan"),
      patch_(spec.nan_patch, seed, "nan_patch") {}

RgbdFrame FaultyCamera::grab() {
  RgbdFrame f = inner_.grab();  // the device's next frame: its clock goes on whatever is delivered
  const double now = f.stamp_s;
  if (!first_stamp_) first_stamp_ = now;
  if (spec_.camera_dies_s >= 0 && now - *first_stamp_ > spec_.camera_dies_s)
    throw Error("no frame within 1 s (device stopped delivering; injected: camera_dies=" +
                formatNumber(spec_.camera_dies_s) + ")");
  ++counts_.frames;
  // Every fault draws once per frame, in this order, whichever ends up acting.
  const bool drop = drop_.step(now), freeze = freeze_.step(now), late = late_.step(now);
  const bool nan = nan_.step(now), patch = patch_.step(now);
  if (spec_.late.on()) {
    history_.push_back(deepCopy(f));
    while (history_.size() > 1 && history_[1].stamp_s <= now - spec_.late_by_s + 1e-9) history_.pop_front();
  }
  if (drop) {
    ++counts_.dropped;
    RgbdFrame none;  // no images: the period passed without a frame
    none.stamp_s = now;
    none.intrinsics = f.intrinsics;
    none.frame_id = f.frame_id;
    return none;
  }
  if (freeze && last_) {
    ++counts_.frozen;
    return *last_;  // the same image and stamp again
  }
  RgbdFrame out = f;
  if (late && !history_.empty()) {
    ++counts_.late;
    out = history_.front();  // exposed late_by_s ago (or the oldest kept), with its own stamp
  }
  if (nan) {
    ++counts_.no_depth;
    const bool zeros = nan_.episodes() % 2 == 0;
    out.depth = cv::Mat(out.depth.size(), CV_32FC1, cv::Scalar(zeros ? 0.0 : std::numeric_limits<double>::quiet_NaN()));
  } else if (patch && gripper_ && out.pose_known && !out.depth.empty()) {
    if (const std::optional<Eigen::Vector3d> g = gripper_()) {
      const Eigen::Vector3d c = out.T_base_camera.inverse() * *g;
      if (c.z() > 0.05) {
        out.depth = out.depth.clone();
        blankDisc(out.depth, out.intrinsics.project(c), out.intrinsics.fx * spec_.nan_patch_radius_m / c.z());
        ++counts_.patched;
      }
    }
  }
  if (spec_.freeze.on()) last_ = deepCopy(out);
  return out;
}

// ---- pan-tilt ---------------------------------------------------------------

FaultyPanTilt::FaultyPanTilt(PanTilt& inner, const FaultSpec& spec, std::uint64_t seed)
    : inner_(inner), stall_(spec.pan_tilt_stall, seed, "pan_tilt_stall"), duration_s_(spec.pan_tilt_stall.duration_s) {}

void FaultyPanTilt::command(double pan_rad, double tilt_rad) {
  ++counts_.mount_commands;
  const double now = inner_.state().stamp_s;
  bool started = false;
  if (stall_.step(now, &started)) {
    if (started) {
      ++counts_.mount_stalls;
      stall_until_s_ = now + duration_s_ - 1e-9;
      inner_.stop();  // it stops where it is
    }
    ++counts_.mount_commands_held;
    held_ = Eigen::Vector2d(pan_rad, tilt_rad);
    return;
  }
  held_.reset();
  inner_.command(pan_rad, tilt_rad);
}

void FaultyPanTilt::stop() {
  held_.reset();
  inner_.stop();
}

PanTiltState FaultyPanTilt::state() const {
  PanTiltState s = inner_.state();
  if (held_ && s.stamp_s >= stall_until_s_) {  // the stall is over: the mount takes the last request
    const Eigen::Vector2d q = *held_;
    held_.reset();
    inner_.command(q.x(), q.y());
    s = inner_.state();
  }
  if (held_) s.commanded = *held_;
  return s;
}

// ---- arm --------------------------------------------------------------------

FaultyArm::FaultyArm(Arm& inner, const FaultSpec& spec, std::uint64_t seed)
    : inner_(inner), spec_(spec), short_draws_(seed, "arm_short"), late_draws_(seed, "arm_late") {}

double FaultyArm::now() const {
  const double t = inner_.state().stamp_s;
  if (!first_s_) first_s_ = t;
  return t;
}

void FaultyArm::checkFailed() const {
  if (spec_.arm_fails_s >= 0 && now() - *first_s_ > spec_.arm_fails_s)
    throw Error("arm: command rejected (controller fault; injected: arm_fails=" + formatNumber(spec_.arm_fails_s) +
                ")");
}

void FaultyArm::deliver() const {
  if (!pending_ || now() < due_s_) return;
  const Eigen::Isometry3d T = *pending_;
  pending_.reset();
  try {
    inner_.commandPose(T);
  } catch (const OutOfReach&) {  // too late to tell the caller: the arm keeps its previous command
    ++counts_.arm_late_refused;
    requested_.reset();
  }
}

void FaultyArm::commandJoints(const JointVector& q) {
  checkFailed();
  pending_.reset(), requested_.reset();
  inner_.commandJoints(q);
}

void FaultyArm::commandPose(const Eigen::Isometry3d& T) {
  checkFailed();
  ++counts_.arm_commands;
  const double t = now();
  const double u_late = late_draws_.uniform(), u_short = short_draws_.uniform();  // both drawn every command
  if (spec_.arm_late_p > 0 && u_late < spec_.arm_late_p) {
    ++counts_.arm_late;
    pending_ = T, due_s_ = t + spec_.arm_late_s - 1e-9;
    requested_ = T;
    return;
  }
  pending_.reset();
  if (spec_.arm_short_p > 0 && u_short < spec_.arm_short_p) {
    const Eigen::Isometry3d from = inner_.state().commanded_pose;
    const double f = spec_.arm_short_fraction;
    Eigen::Isometry3d to = Eigen::Isometry3d::Identity();
    to.linear() = Eigen::Quaterniond(from.linear()).slerp(f, Eigen::Quaterniond(T.linear())).toRotationMatrix();
    to.translation() = from.translation() + f * (T.translation() - from.translation());
    inner_.commandPose(to);  // OutOfReach passes: the caller's request was not taken
    ++counts_.arm_short;
    requested_ = T;
    return;
  }
  inner_.commandPose(T);
  requested_.reset();
}

void FaultyArm::commandGripper(double opening_m) {
  checkFailed();
  inner_.commandGripper(opening_m);
}

void FaultyArm::stop() {
  pending_.reset(), requested_.reset();
  inner_.stop();
}

ArmState FaultyArm::state() const {
  deliver();
  ArmState s = inner_.state();
  if (!first_s_) first_s_ = s.stamp_s;
  if (requested_) s.commanded_pose = *requested_;
  return s;
}

// ---- the three --------------------------------------------------------------

FaultInjector::FaultInjector(const FaultSpec& spec, std::uint64_t seed, RgbdCamera& camera, Arm& arm, PanTilt& pan_tilt,
                             GripperLocator gripper)
    : camera_(camera, spec, seed,
              gripper ? std::move(gripper) : GripperLocator([&arm]() -> std::optional<Eigen::Vector3d> {
                return arm.state().estimated_pose.translation();
              })),
      arm_(arm, spec, seed),
      pan_tilt_(pan_tilt, spec, seed) {}

FaultCounts FaultInjector::counts() const {
  FaultCounts c = camera_.counts();
  c += arm_.counts();
  c += pan_tilt_.counts();
  return c;
}

// ---- the controller's side --------------------------------------------------

void WorkspaceGuard::commandPose(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d c = T * centre_;
  if (!box_.contains(c)) {
    ++refused_;
    char b[256];
    std::snprintf(b, sizeof b,
                  "pose refused: grasp centre (%.3f, %.3f, %.3f) m outside the workspace [%.2f, %.2f] x [%.2f, %.2f] x "
                  "[%.2f, %.2f] m (grasp.yaml workspace)",
                  c.x(), c.y(), c.z(), box_.min_m.x(), box_.max_m.x(), box_.min_m.y(), box_.max_m.y(), box_.min_m.z(),
                  box_.max_m.z());
    throw OutsideWorkspace(b);
  }
  inner_.commandPose(T);
}

std::string frameFault(const RgbdFrame& f, double last_valid_stamp_s, double pan_tilt_stamp_s, double max_age_s) {
  if (f.depth.empty() && f.color.empty()) return "dropped";
  if (last_valid_stamp_s > -1e299) {
    if (f.stamp_s == last_valid_stamp_s) return "frozen";
    if (f.stamp_s < last_valid_stamp_s) return "late";
  }
  if (pan_tilt_stamp_s - f.stamp_s > max_age_s) return "late";
  if (f.depth.type() == CV_32FC1) {
    for (int y = 0; y < f.depth.rows; ++y) {
      const float* row = f.depth.ptr<float>(y);
      for (int x = 0; x < f.depth.cols; ++x)
        if (std::isfinite(row[x]) && row[x] > 0) return "";
    }
    return "no depth";
  }
  return "";  // another type: perception names it
}

// ---- reading a run's log ----------------------------------------------------

std::optional<WatchdogStop> watchdogStopOf(const std::vector<StepRecord>& steps, double watchdog_s) {
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (!steps[i].watchdog_stop) continue;
    WatchdogStop w;
    w.stop_s = steps[i].time_s;
    w.last_valid_s = steps[i].last_valid_frame_s;
    std::vector<double> dt;
    for (std::size_t k = 1; k < steps.size(); ++k) dt.push_back(steps[k].time_s - steps[k - 1].time_s);
    if (!dt.empty()) {
      std::nth_element(dt.begin(), dt.begin() + std::ptrdiff_t(dt.size() / 2), dt.end());
      w.period_s = dt[dt.size() / 2];
    }
    w.latency_s = w.stop_s - (w.last_valid_s + watchdog_s);
    w.latency_periods = w.period_s > 0 ? w.latency_s / w.period_s : std::numeric_limits<double>::infinity();
    return w;
  }
  return std::nullopt;
}

int stepsCommandedOutside(const std::vector<StepRecord>& steps, const WorkspaceBox& box) {
  int n = 0;
  for (const StepRecord& s : steps) n += !box.contains(s.commanded);
  return n;
}

}  // namespace vsgrasp
