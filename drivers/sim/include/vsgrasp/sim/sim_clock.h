#pragma once
// Time in the simulated world (configs/worlds/NAME.yaml `camera` and `compute`).
//
// A real robot does not wait for its computer: while perception and control
// run, the arm goes on moving and the camera goes on exposing frames, and a
// frame reaches the controller some time after its exposure. SimClock is the
// simulated drivers' shared clock. With compute `measured`, every driver call
// (a grab, a command, a state read) first advances the physics by the wall time
// the controller spent since the previous driver call returned (times
// `compute_scale`, to stand for a slower or faster computer); the drivers' own
// time (physics, rendering) is not counted. With compute `free` the physics
// advances only while a grab waits for its frame: the lock-step of tests.
#include <chrono>
#include <string>
#include <vector>

namespace vsgrasp {

class ConfigNode;
class MujocoWorld;

enum class ComputeTime { free, measured };

struct SimTimeParams {
  double camera_latency_s = 0;  // exposure to delivery of a frame
  ComputeTime compute = ComputeTime::free;
  double compute_scale = 1;  // measured: the physics advances by the wall time times this
  // Where `compute` came from: the world file, or the VSGRASP_SIM_COMPUTE environment
  // variable that overrides it (tests set it to free: reproducible trials).
  std::string compute_source;
  void validate() const;
};
const char* toString(ComputeTime c);
// The world file's `camera` and `compute` sections, then VSGRASP_SIM_COMPUTE
// (free | measured) when set. Throws vsgrasp::Error naming the file and field, or
// the variable, of a bad value.
SimTimeParams parseSimTimeParams(const ConfigNode& world);

class SimClock {
 public:
  SimClock(MujocoWorld& world, const SimTimeParams& p);
  const SimTimeParams& params() const { return p_; }

  // A driver call: its constructor catches the physics up with the controller's
  // compute time (measured), its destructor restarts the stopwatch. Nested calls
  // (a grab that commands nothing) count once. A null clock does nothing.
  class Call {
   public:
    explicit Call(SimClock* c) : c_(c) {
      if (c_) c_->enter();
    }
    ~Call() {
      if (c_) c_->leave();
    }
    Call(const Call&) = delete;
    Call& operator=(const Call&) = delete;

   private:
    SimClock* c_;
  };

  // Steps the physics until its time reaches t (to the nearest step; never back).
  void advanceTo(double t_s);
  // While advanceTo runs: the time it steps to (observers skip work it makes moot).
  double advancingTo() const { return advancing_to_; }
  // Controller time counted so far (s, scaled).
  double computeTotal_s() const { return compute_total_s_; }
  // The camera calls this at each grab: the controller time since the previous grab is one
  // control step's (the perception and control of a frame), kept in steps().
  void endStep();
  const std::vector<double>& steps_s() const { return steps_s_; }

 private:
  void enter();
  void leave();
  MujocoWorld& world_;
  SimTimeParams p_;
  int depth_ = 0;
  bool started_ = false;
  std::chrono::steady_clock::time_point left_at_;
  double debt_s_ = 0;  // compute time not yet stepped (less than a physics step)
  double advancing_to_ = 0;
  double compute_total_s_ = 0, step_s_ = 0;
  std::vector<double> steps_s_;
};

}  // namespace vsgrasp
