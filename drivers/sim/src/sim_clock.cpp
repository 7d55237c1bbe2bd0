#include "vsgrasp/sim/sim_clock.h"

#include <cmath>
#include <cstdlib>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/sim/mujoco_world.h"

namespace vsgrasp {

const char* toString(ComputeTime c) { return c == ComputeTime::measured ? "measured" : "free"; }

void SimTimeParams::validate() const {
  if (!(camera_latency_s >= 0 && camera_latency_s <= 2)) throw Error("sim time: camera latency_s must be in [0, 2]");
  if (!(compute_scale > 0 && compute_scale <= 100)) throw Error("sim time: compute scale must be in (0, 100]");
}

SimTimeParams parseSimTimeParams(const ConfigNode& world) {
  SimTimeParams p;
  const ConfigNode camera = world.child("camera");
  p.camera_latency_s = camera.number("latency_s", 0.0, 2.0);
  camera.rejectUnknownKeys();
  const ConfigNode compute = world.child("compute");
  p.compute = compute.choice("mode", {"free", "measured"}) == "measured" ? ComputeTime::measured : ComputeTime::free;
  p.compute_scale = compute.number("scale", 0.01, 100.0);
  compute.rejectUnknownKeys();
  p.compute_source = compute.file() + " " + compute.path("mode");
  if (const char* env = std::getenv("VSGRASP_SIM_COMPUTE"); env && *env) {
    const std::string v = env;
    if (v != "free" && v != "measured")
      throw Error("VSGRASP_SIM_COMPUTE='" + v + "': must be free or measured (it overrides the world's compute.mode, " +
                  p.compute_source + ")");
    p.compute = v == "measured" ? ComputeTime::measured : ComputeTime::free;
    p.compute_source = "VSGRASP_SIM_COMPUTE";
  }
  return p;
}

SimClock::SimClock(MujocoWorld& world, const SimTimeParams& p) : world_(world), p_(p) {
  p_.validate();
  advancing_to_ = world_.time();
}

void SimClock::enter() {
  if (depth_++ > 0) return;
  if (p_.compute != ComputeTime::measured || !started_) return;
  // The controller's time since the last driver call returned, as the physics' time.
  const double spent_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - left_at_).count() * p_.compute_scale;
  compute_total_s_ += spent_s;
  step_s_ += spent_s;
  advanceTo(world_.time() + debt_s_ + spent_s);
}

void SimClock::leave() {
  if (--depth_ > 0) return;
  started_ = true;
  left_at_ = std::chrono::steady_clock::now();
}

void SimClock::endStep() {
  if (p_.compute != ComputeTime::measured) return;
  steps_s_.push_back(step_s_);
  step_s_ = 0;
}

void SimClock::advanceTo(double t_s) {
  const double dt = world_.timestep();
  const double t0 = world_.time();
  const int steps = t_s > t0 ? int(std::floor((t_s - t0) / dt + 0.5)) : 0;
  // Compute time shorter than a step is kept for the next call, not lost.
  if (p_.compute == ComputeTime::measured) debt_s_ = std::max(0.0, t_s - t0 - steps * dt);
  const double before = advancing_to_;
  advancing_to_ = t0 + steps * dt;
  world_.step(steps);
  advancing_to_ = std::max(before, world_.time());
}

}  // namespace vsgrasp
