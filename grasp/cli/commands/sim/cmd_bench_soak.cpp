// `vsgrasp bench soak`: the grasp loop's perception run for many frames in one
// process — organised cloud, ROIs, SURF, reference database and position filter
// (ObjectLocaliser::step) and gripper tracking (GripperTrack::update) on every
// frame — to show that memory does not creep and frame times do not drift or
// spike over a long run.
//
// Rendering is slow (~60 ms a frame), so a pool of simulated frames is rendered
// once: per placement (seeds 1..P, the trials' world and profile), frames with
// the arm at home (the detect phase) and frames of the approach (the open gripper
// driven stop by stop as the task plans it for the true object, the pan-tilt
// keeping the estimated gripper in view as CameraFocus does), stored in order.
// The soak then replays the pool as a sequence of tasks of --task-frames frames:
// each task is one placement's frames (its detect frames once, then its approach
// frames forwards and backwards, so the gripper's motion stays continuous for the
// tracker), restamped on a 30 Hz clock, with the localiser and the tracker reset
// at its start and the tracker started at its first approach frame, as a new
// task does. Targets: RSS growth <= 2 % after the first 1,000 frames; p99 frame
// time <= 2x the median.
#include <malloc.h>

#include <cstddef>

#include "vsgrasp/clouds/heap_tuning.h"
#if VSGRASP_MALLOC_IS_ASAN
// The sanitizer runtime's allocator interface (clang's <sanitizer/allocator_interface.h>,
// which gcc 12 does not ship; libasan exports both).
extern "C" std::size_t __sanitizer_get_current_allocated_bytes();
extern "C" std::size_t __sanitizer_get_free_bytes();
#endif
#include <sys/resource.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <vector>

#include "bench_stats.h"
#include "command_registry.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/experiments/sim_trial.h"
#include "vsgrasp/grasp/block_params.h"
#include "vsgrasp/grasp/blocks/approach_plan.h"
#include "vsgrasp/grasp/blocks/camera_focus.h"
#include "vsgrasp/grasp/blocks/gripper_track.h"
#include "vsgrasp/grasp/blocks/object_localiser.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_cell.h"

namespace vsgrasp::cli {

namespace {

constexpr double kFrameRateHz = 30;

struct BenchSoakOptions : CommonOptions {
  std::string world = "harsh", profile = kDefaultProfile;
  long frames = 100000;
  int pool = 200, placements = 5, task_frames = 300;
  long baseline = 1000, sample_every = 10000;
  double max_growth_pct = 2, max_p99_ratio = 2;
};

// One rendered frame and what the controller knew when it was taken.
struct PoolFrame {
  RgbdFrame frame;
  Eigen::Isometry3d estimated_pose = Eigen::Isometry3d::Identity();  // G in base, the controller's
  double opening_m = 0;
};

// One placement's frames in the pool: [detect, approach) at home, [approach, end) approaching.
struct PoolTask {
  int detect = 0, approach = 0, end = 0;
};

struct Pool {
  std::vector<PoolFrame> frames;
  std::vector<PoolTask> tasks;
  double render_s = 0;
  double mib = 0;  // the frames' image bytes
};

double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// Current (not peak) resident set size.
double rssMiB() {
  long size = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &size, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

struct MemorySample {
  long frame = 0;            // frames run before it
  double rss_mib = 0;        // resident set
  double heap_mib = 0;       // malloc: bytes handed out and in use (arenas + mmapped blocks)
  double heap_free_mib = 0;  // malloc: bytes held free in the arenas (fragmentation, not yet returned)
};

MemorySample sampleMemory(long frame) {
  MemorySample s;
  s.frame = frame;
  s.rss_mib = rssMiB();
#if VSGRASP_MALLOC_IS_ASAN
  // AddressSanitizer replaces malloc (mallinfo2() reads zero): its allocator's figures.
  s.heap_mib = double(__sanitizer_get_current_allocated_bytes()) / (1024.0 * 1024.0);
  s.heap_free_mib = double(__sanitizer_get_free_bytes()) / (1024.0 * 1024.0);
#else
  const struct mallinfo2 m = mallinfo2();
  s.heap_mib = double(m.uordblks + m.hblkhd) / (1024.0 * 1024.0);
  s.heap_free_mib = double(m.fordblks) / (1024.0 * 1024.0);
#endif
  return s;
}

// The approach's stop (as ApproachPlan holds it) commanded; unreachable ones skipped as the task does.
void commandStop(SimArm& arm, ApproachPlan& plan) {
  for (;;) {
    try {
      arm.commandPose(plan.current());
      return;
    } catch (const OutOfReach&) {
      if (!plan.skip()) throw;
    }
  }
}

// Renders `n` frames of placement `seed`: about a quarter with the arm at home, the rest
// of the approach from the first stop on (the transit from home is not kept).
PoolTask renderPlacement(const BenchSoakOptions& o, std::uint64_t seed, int n, Pool& pool) {
  SimTrialOptions so;
  so.object = o.object, so.world = o.world, so.profile = o.profile, so.config_dir = o.config_dir, so.seed = seed;
  SimTrialRig rig(so, false);  // lock-step: the soak paces itself
  const GraspTaskInputs& in = rig.inputs;
  const Eigen::Vector3d centre_G = graspCentreInGripper(in.robot.gripper);
  const PanTiltGeometry mount = withModelError(in.robot.pan_tilt, in.model_error_m);
  const CameraFocus focus(mount, cameraFocusParams(in.config));
  auto grab = [&] {
    PoolFrame p;
    p.frame = rig.camera->grab();
    const PanTiltState pt = rig.pan_tilt->state();
    p.frame.T_base_camera = cameraPoseInBase(mount, pt.measured.x(), pt.measured.y());
    p.frame.pose_known = true;
    const ArmState as = rig.arm->state();
    p.estimated_pose = as.estimated_pose;
    p.opening_m = as.gripper_width_m;
    return std::make_pair(p, as);
  };
  PoolTask t;
  t.detect = int(pool.frames.size());
  const int detect = std::max(1, n / 4);
  for (int i = 0; i < 10; ++i) grab();  // the sensor model's first frames, untimed by the task too
  for (int i = 0; i < detect; ++i) pool.frames.push_back(grab().first);
  t.approach = int(pool.frames.size());
  // The plan for the true object (the localiser's estimate is what the task plans from; the
  // soak needs the gripper where the task would bring it, not the localiser's error).
  ApproachPlan plan(approachPlanParams(in.config, makeVisualServo(in.config, true).stopsAlongApproach()),
                    in.robot.gripper);
  const Eigen::Vector3d axis = rig.object_truth + Eigen::Vector3d(0, 0, in.object.height_m / 2);
  plan.plan(axis, in.object);
  rig.arm->commandGripper(in.robot.gripper.max_opening_m);
  commandStop(*rig.arm, plan);
  constexpr int kSettleFrames = 3;  // frames at rest at each stop before the next
  bool transit = true;              // the move from home to the first stop
  int rest = 0;
  for (int guard = 0; int(pool.frames.size()) < t.approach + (n - detect); ++guard) {
    if (guard > 30 * 120) throw Error("bench soak: the approach of placement " + std::to_string(seed) + " did not end");
    auto [p, as] = grab();
    if (const auto pt = focus.step(as.estimated_pose * centre_G, p.frame.T_base_camera))
      rig.pan_tilt->command(pt->x(), pt->y());
    // At rest at the stop: not moving and where it was sent (a command is not always moving on the next frame).
    const bool at_stop =
        !as.moving && (as.estimated_pose.translation() - as.commanded_pose.translation()).norm() < 0.005;
    if (!at_stop) {
      rest = 0;
    } else {
      transit = false;
      if (++rest >= kSettleFrames && !plan.last()) {
        plan.advance();
        commandStop(*rig.arm, plan);
        rest = 0;
      }
    }
    if (!transit) pool.frames.push_back(std::move(p));
  }
  t.end = int(pool.frames.size());
  return t;
}

Pool renderPool(const BenchSoakOptions& o) {
  const auto t0 = Clock::now();
  Pool pool;
  pool.frames.reserve(std::size_t(o.pool));
  const int placements = std::min(o.placements, o.pool);
  for (int s = 0; s < placements; ++s) {
    const int n = o.pool / placements + (s < o.pool % placements ? 1 : 0);
    if (!o.json) std::fprintf(stderr, "bench soak: rendering placement %d/%d (%d frames)\n", s + 1, placements, n);
    pool.tasks.push_back(renderPlacement(o, std::uint64_t(s + 1), n, pool));
  }
  for (const PoolFrame& p : pool.frames)
    pool.mib +=
        double(p.frame.color.total() * p.frame.color.elemSize() + p.frame.depth.total() * p.frame.depth.elemSize()) /
        (1024.0 * 1024.0);
  pool.render_s = msSince(t0) / 1e3;
  return pool;
}

// Frame k of a task of placement t: its detect frames once, then its approach frames back and forth.
int taskFrame(const PoolTask& t, long k) {
  const long detect = t.approach - t.detect, approach = t.end - t.approach;
  if (k < detect || approach == 0) return t.detect + int(k % (t.end - t.detect));
  const long period = approach > 1 ? 2 * approach - 2 : 1;
  const long m = (k - detect) % period;
  return t.approach + int(m < approach ? m : period - m);
}

struct SoakFigures {
  std::vector<double> frame_ms, cpu_ms;
  std::vector<MemorySample> memory;
  MemorySample start, baseline, end;
  long baseline_frame = 0;
  long tasks = 0, frames_with_detections = 0, frames_reliable = 0, approach_frames = 0, approach_frames_gripper = 0;
  double wall_s = 0;
  double load_start[3] = {0, 0, 0}, load_end[3] = {0, 0, 0};
  long involuntary_switches = 0;
};

long involuntarySwitches() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_nivcsw;
}

SoakFigures soak(const BenchSoakOptions& o, const Pool& pool, const ReferenceDatabase& db) {
  // Every buffer the soak itself fills is allocated before the first frame, so its growth is the loop's.
  SoakFigures fig;
  fig.frame_ms.reserve(std::size_t(o.frames));
  fig.cpu_ms.reserve(std::size_t(o.frames));
  fig.memory.reserve(std::size_t(o.frames / o.sample_every + 4));
  fig.baseline_frame = std::max(1L, std::min(o.baseline, o.frames / 2));
  // The task's inputs (configs and profile as a trial loads them).
  const GraspTaskInputs in = loadGraspTaskInputs(o.config_dir, o.profile, o.object, GraspMethod::VGG, 1);
  const Eigen::Vector3d centre_G = graspCentreInGripper(in.robot.gripper);
  ObjectLocaliser localiser(in.detector, in.position_filter, in.object, db, in.seed);
  GripperTrack track(in.gripper, in.robot.gripper, gripperTrackParams(in.config));
  getloadavg(fig.load_start, 3);
  const long switches0 = involuntarySwitches();
  fig.start = sampleMemory(0);
  fig.memory.push_back(fig.start);
  const auto wall0 = Clock::now();
  long k = 0;  // frame within the task
  double task_t0 = 0;
  const PoolTask* task = nullptr;
  for (long i = 0; i < o.frames; ++i, ++k) {
    if (i % o.task_frames == 0) {
      task = &pool.tasks[std::size_t(fig.tasks % long(pool.tasks.size()))];
      ++fig.tasks;
      k = 0;
      task_t0 = double(i) / kFrameRateHz;
      localiser.reset();
      track.reset();
    }
    const PoolFrame& p = pool.frames[std::size_t(taskFrame(*task, k))];
    const bool approach = &p - pool.frames.data() >= task->approach;
    RgbdFrame f = p.frame;  // a shallow copy: the pool's images, this frame's stamp
    f.stamp_s = double(i) / kFrameRateHz;
    const double t = f.stamp_s - task_t0;
    // The tracker starts at the task's first frame (the arm at home) and again when the
    // approach begins, as the task starts it then.
    if (k == 0 || (approach && k == task->approach - task->detect))
      track.start(p.estimated_pose * centre_G, f.stamp_s, t);
    TrackInput ti;
    ti.t_s = t, ti.estimated_pose = p.estimated_pose, ti.opening_m = p.opening_m;
    const double cpu0 = threadCpuMs();
    const auto t0 = Clock::now();
    const LocaliserOutput lo = localiser.step(f, t);
    const TrackOutput to = track.update(f, ti);
    fig.frame_ms.push_back(msSince(t0));
    fig.cpu_ms.push_back(threadCpuMs() - cpu0);
    fig.frames_with_detections += lo.detections > 0;
    fig.frames_reliable += lo.reliable();
    fig.approach_frames += approach;
    fig.approach_frames_gripper += approach && to.failure.empty();
    const long done = i + 1;
    if (done == fig.baseline_frame) fig.baseline = sampleMemory(done);
    if (done == fig.baseline_frame || done % o.sample_every == 0 || done == o.frames) {
      fig.memory.push_back(done == fig.baseline_frame ? fig.baseline : sampleMemory(done));
      if (!o.json && done % o.sample_every == 0)
        std::fprintf(stderr, "bench soak: %ld frames, RSS %.1f MiB\n", done, fig.memory.back().rss_mib);
    }
  }
  fig.wall_s = msSince(wall0) / 1e3;
  fig.end = fig.memory.back();
  fig.involuntary_switches = involuntarySwitches() - switches0;
  getloadavg(fig.load_end, 3);
  return fig;
}

struct Quantiles {
  double p50, p99, max;
};
Quantiles quantiles(const std::vector<double>& v) {
  return {nearestRankQuantile(v, 0.5), nearestRankQuantile(v, 0.99), nearestRankQuantile(v, 1.0)};
}

// The figures the targets are judged on.
struct Verdict {
  Quantiles w, c, off;  // wall, thread CPU, and the difference: time the thread was ready but not running
  double growth_mib, growth_pct, ratio, cpu_ratio;
  bool rss_ok, time_ok;
  long n;
};
Verdict verdictOf(const BenchSoakOptions& o, const SoakFigures& fig) {
  Verdict v;
  v.w = quantiles(fig.frame_ms), v.c = quantiles(fig.cpu_ms);
  std::vector<double> off(fig.frame_ms.size());
  for (std::size_t i = 0; i < off.size(); ++i) off[i] = std::max(0.0, fig.frame_ms[i] - fig.cpu_ms[i]);
  v.off = quantiles(off);
  v.growth_mib = fig.end.rss_mib - fig.baseline.rss_mib;
  v.growth_pct = 100 * v.growth_mib / fig.baseline.rss_mib;
  v.ratio = v.w.p99 / v.w.p50, v.cpu_ratio = v.c.p99 / v.c.p50;
  v.rss_ok = v.growth_pct <= o.max_growth_pct, v.time_ok = v.ratio <= o.max_p99_ratio;
  v.n = long(fig.frame_ms.size());
  return v;
}

void printSoakJson(const BenchSoakOptions& o, const Pool& pool, const SoakFigures& fig) {
  const Verdict v = verdictOf(o, fig);
  const Quantiles &w = v.w, &c = v.c;
  const double growth_mib = v.growth_mib, growth_pct = v.growth_pct, ratio = v.ratio, cpu_ratio = v.cpu_ratio;
  const bool rss_ok = v.rss_ok, time_ok = v.time_ok;
  const long n = v.n;
  nlohmann::json j;
  j["object"] = o.object;
  j["world"] = o.world;
  j["profile"] = o.profile;
  j["threads"] = 1;
  j["frames"] = n;
  j["pool_frames"] = int(pool.frames.size());
  j["placements"] = int(pool.tasks.size());
  j["pool_mib"] = pool.mib;
  j["render_s"] = pool.render_s;
  j["task_frames"] = o.task_frames;
  j["tasks"] = fig.tasks;
  j["wall_s"] = fig.wall_s;
  j["frames_per_s"] = double(n) / fig.wall_s;
  j["baseline_frame"] = fig.baseline_frame;
  j["rss_mib"] = {{"start", fig.start.rss_mib}, {"baseline", fig.baseline.rss_mib}, {"end", fig.end.rss_mib}};
  j["heap_in_use_mib"] = {
      {"start", fig.start.heap_mib}, {"baseline", fig.baseline.heap_mib}, {"end", fig.end.heap_mib}};
  j["heap_free_mib"] = {
      {"start", fig.start.heap_free_mib}, {"baseline", fig.baseline.heap_free_mib}, {"end", fig.end.heap_free_mib}};
  j["rss_growth_mib"] = growth_mib;
  j["rss_growth_pct"] = growth_pct;
  j["rss_growth_pct_without_pool"] = 100 * growth_mib / (fig.baseline.rss_mib - pool.mib);
  // Each sample with the frame times of the frames since the one before (drift over the run).
  for (std::size_t i = 0; i < fig.memory.size(); ++i) {
    const MemorySample& s = fig.memory[i];
    nlohmann::json e = {{"frame", s.frame},
                        {"rss_mib", s.rss_mib},
                        {"heap_in_use_mib", s.heap_mib},
                        {"heap_free_mib", s.heap_free_mib}};
    if (i > 0 && s.frame > fig.memory[i - 1].frame) {
      const auto from = fig.frame_ms.begin() + fig.memory[i - 1].frame, to = fig.frame_ms.begin() + s.frame;
      const auto cfrom = fig.cpu_ms.begin() + fig.memory[i - 1].frame, cto = fig.cpu_ms.begin() + s.frame;
      const Quantiles wq = quantiles({from, to}), cq = quantiles({cfrom, cto});
      e["window_frame_ms"] = {{"p50", wq.p50}, {"p99", wq.p99}, {"max", wq.max}};
      e["window_cpu_ms"] = {{"p50", cq.p50}, {"p99", cq.p99}, {"max", cq.max}};
    }
    j["memory_samples"].push_back(e);
  }
  j["frame_ms"] = {{"p50", w.p50}, {"p99", w.p99}, {"max", w.max}};
  j["p99_over_p50"] = ratio;
  j["cpu_ms"] = {{"p50", c.p50}, {"p99", c.p99}, {"max", c.max}};
  j["cpu_p99_over_p50"] = cpu_ratio;
  j["off_cpu_ms"] = {{"p50", v.off.p50}, {"p99", v.off.p99}, {"max", v.off.max}};
  j["load_average"] = {{"start", {fig.load_start[0], fig.load_start[1], fig.load_start[2]}},
                       {"end", {fig.load_end[0], fig.load_end[1], fig.load_end[2]}}};
  j["cpus"] = sysconf(_SC_NPROCESSORS_ONLN);
  j["involuntary_context_switches"] = fig.involuntary_switches;
  j["frames_with_detections"] = fig.frames_with_detections;
  j["frames_reliable"] = fig.frames_reliable;
  j["approach_frames"] = fig.approach_frames;
  j["approach_frames_with_gripper"] = fig.approach_frames_gripper;
  j["targets"] = {{"rss_growth_pct_max", o.max_growth_pct}, {"p99_over_p50_max", o.max_p99_ratio}};
  j["meets_rss_target"] = rss_ok;
  j["meets_p99_target"] = time_ok;
  j["pass"] = rss_ok && time_ok;
  printJson(j);
}

void print(const BenchSoakOptions& o, const Pool& pool, const SoakFigures& fig) {
  if (o.json) return printSoakJson(o, pool, fig);
  const Verdict v = verdictOf(o, fig);
  const Quantiles &w = v.w, &c = v.c;
  const double growth_mib = v.growth_mib, growth_pct = v.growth_pct, ratio = v.ratio, cpu_ratio = v.cpu_ratio;
  const bool rss_ok = v.rss_ok, time_ok = v.time_ok;
  const long n = v.n;
  std::printf(
      "soak: %ld frames of perception (localiser step + gripper tracker update), one thread, in %.1f s: %.1f "
      "frames/s\n",
      n, fig.wall_s, double(n) / fig.wall_s);
  std::printf(
      "  pool: %zu simulated frames of %s (%zu placements, %s world), %.0f MiB, rendered in %.1f s; "
      "%ld tasks of %d frames, reset at each\n",
      pool.frames.size(), o.object.c_str(), pool.tasks.size(), o.world.c_str(), pool.mib, pool.render_s, fig.tasks,
      o.task_frames);
  std::printf(
      "  frames with detections: %ld/%ld, reliable estimate: %ld/%ld; approach frames with the gripper measured: "
      "%ld/%ld\n",
      fig.frames_with_detections, n, fig.frames_reliable, n, fig.approach_frames_gripper, fig.approach_frames);
  std::printf(
      "  RSS: start %.1f MiB, after %ld frames %.1f MiB, end %.1f MiB: growth after the first %ld frames %+.1f MiB = "
      "%+.2f %%\n",
      fig.start.rss_mib, fig.baseline_frame, fig.baseline.rss_mib, fig.end.rss_mib, fig.baseline_frame, growth_mib,
      growth_pct);
  std::printf("  (the pool's %.0f MiB of images are in the RSS throughout: growth %+.2f %% of the RSS without them)\n",
              pool.mib, 100 * growth_mib / (fig.baseline.rss_mib - pool.mib));
  std::printf(
      "  heap in use: start %.1f MiB, after %ld frames %.1f MiB, end %.1f MiB (free in the arenas: %.1f, %.1f, %.1f "
      "MiB)\n",
      fig.start.heap_mib, fig.baseline_frame, fig.baseline.heap_mib, fig.end.heap_mib, fig.start.heap_free_mib,
      fig.baseline.heap_free_mib, fig.end.heap_free_mib);
  std::printf("  frame time: p50 %.2f ms, p99 %.2f ms, max %.2f ms; p99/p50 %.3f\n", w.p50, w.p99, w.max, ratio);
  std::printf("  thread CPU time: p50 %.2f ms, p99 %.2f ms, max %.2f ms; p99/p50 %.3f\n", c.p50, c.p99, c.max,
              cpu_ratio);
  std::printf("  off-CPU time (wall - thread CPU, other processes running): p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              v.off.p50, v.off.p99, v.off.max);
  std::printf("  load average: %.2f at the start, %.2f at the end (%ld CPUs); involuntary context switches: %ld\n",
              fig.load_start[0], fig.load_end[0], sysconf(_SC_NPROCESSORS_ONLN), fig.involuntary_switches);
  if (fig.memory.size() > 2) {
    std::printf("  %10s %10s %10s %12s %12s %12s\n", "frames", "RSS MiB", "heap MiB", "p50 ms", "p99 ms", "CPU p99 ms");
    for (std::size_t i = 1; i < fig.memory.size(); ++i) {
      const MemorySample& s = fig.memory[i];
      const long a = fig.memory[i - 1].frame, b = s.frame;
      const Quantiles wq = quantiles({fig.frame_ms.begin() + a, fig.frame_ms.begin() + b});
      const Quantiles cq = quantiles({fig.cpu_ms.begin() + a, fig.cpu_ms.begin() + b});
      std::printf("  %10ld %10.1f %10.1f %12.2f %12.2f %12.2f\n", b, s.rss_mib, s.heap_mib, wq.p50, wq.p99, cq.p99);
    }
  }
  std::printf("  RSS growth after %ld frames: %.2f %% <= %.1f %%: %s\n", fig.baseline_frame, growth_pct,
              o.max_growth_pct, rss_ok ? "PASS" : "FAIL");
  std::printf("  p99 / p50: %.3f <= %.1f: %s\n", ratio, o.max_p99_ratio, time_ok ? "PASS" : "FAIL");
}

void checkOptions(const BenchSoakOptions& o) {
  auto atLeast = [](const char* name, long v, long min) {
    if (v < min)
      throw Error(std::string(name) + ": must be at least " + std::to_string(min) + " (got " + std::to_string(v) + ")");
  };
  atLeast("--frames", o.frames, 1);
  atLeast("--pool", o.pool, 1);
  atLeast("--placements", o.placements, 1);
  atLeast("--task-frames", o.task_frames, 1);
  atLeast("--baseline", o.baseline, 1);
  atLeast("--sample-every", o.sample_every, 1);
  if (o.frames > 100000000) throw Error("--frames: at most 100000000 (got " + std::to_string(o.frames) + ")");
  if (o.pool > 20000) throw Error("--pool: at most 20000 frames (2 MiB each; got " + std::to_string(o.pool) + ")");
  if (o.placements > 1000) throw Error("--placements: at most 1000 (got " + std::to_string(o.placements) + ")");
}

void runBenchSoak(const BenchSoakOptions& o) {
  checkOptions(o);
  cv::setNumThreads(1);  // one thread, as bench perception: the loop's own time, not the pool's
  SimTrialOptions so;
  so.object = o.object, so.world = o.world, so.profile = o.profile, so.config_dir = o.config_dir;
  const ReferenceDatabase db = simulatedTrialDatabase(so);
  const Pool pool = renderPool(o);
  if (!o.json)
    std::fprintf(stderr, "bench soak: %zu frames rendered in %.1f s; running %ld frames\n", pool.frames.size(),
                 pool.render_s, o.frames);
  const SoakFigures fig = soak(o, pool, db);
  print(o, pool, fig);
}

}  // namespace

const CommandRegistration kBenchSoakCommand{
    {"bench soak",
     "The perception loop for many frames in one process: RSS at start/after 1000 frames/end, p50/p99/max frame time",
     kConfigDir | kJson | kObject, "print the figures as JSON"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<BenchSoakOptions>();
      cmd->add_option("--frames", o->frames, "frames to run")->capture_default_str();
      cmd->add_option("--pool", o->pool, "simulated frames rendered once and replayed")->capture_default_str();
      cmd->add_option("--placements", o->placements, "object placements in the pool (seeds 1..N)")
          ->capture_default_str();
      cmd->add_option("--task-frames", o->task_frames, "frames per task: the localiser and tracker are reset at each")
          ->capture_default_str();
      cmd->add_option("--baseline", o->baseline, "frames before the RSS the growth is measured from")
          ->capture_default_str();
      cmd->add_option("--sample-every", o->sample_every, "frames between memory samples")->capture_default_str();
      cmd->add_option("--max-growth", o->max_growth_pct, "target: RSS growth after the baseline, %")
          ->capture_default_str();
      cmd->add_option("--max-p99-ratio", o->max_p99_ratio, "target: p99 / median frame time")->capture_default_str();
      cmd->add_option("--world", o->world, "simulated conditions (configs/worlds/NAME.yaml), as trials")
          ->capture_default_str();
      cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd->callback([o] { runBenchSoak(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
