#pragma once
// The simulated work cell: the MuJoCo world of configs/sim/, the object
// placement of a trial, and the RGB-D camera with its depth sensor model
// (the Xtion's structured light by default, or D4xx-like active stereo).
#include <deque>
#include <random>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/sim_clock.h"
#include "vsgrasp/sim/sim_config.h"

namespace vsgrasp {

// Where a placed object is and how much of it the camera sees: the ground truth
// that scores a segmentation of a simulated frame (`sim snapshot` writes it).
struct ObjectInView {
  std::string name;
  Eigen::Vector3d base_m = Eigen::Vector3d::Zero();  // centre of its base, camera optical frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   // unit, base to top, camera optical frame
  double radius_m = 0.0, height_m = 0.0;             // its cylinder (objects.yaml)
  // Of the points of its side and top that face the camera and fall in the image
  // (a 2 mm grid), the fraction whose pixel the noise-free depth shows at that
  // point's depth: 1 when nothing hides it, 0 when another object or the image
  // border hides all of it.
  double visible_fraction = 0.0;
  int visible_px = 0;  // pixels where it is seen
};

class SimCell {
 public:
  SimCell(const SimConfig& config, const ObjectCatalog& objects, std::uint64_t seed);
  MujocoWorld& world() { return world_; }
  const SimConfig& config() const { return cfg_; }

  // Puts `object` at a random place inside the placement circle with a
  // random turn about the vertical and parks the others; returns the base of
  // its axis (on the table). Throws naming the object when the scene lacks it.
  Eigen::Vector3d placeObject(const std::string& object);
  // Several objects at random non-overlapping places in the circle (at least
  // kPlacementGapM between their sides), the others parked; bases in the
  // order given. Throws naming the objects when they do not fit.
  std::vector<Eigen::Vector3d> placeObjects(const std::vector<std::string>& objects);
  static constexpr double kPlacementGapM = 0.01;
  // Distractors (beyond the paper): `names`, other objects of the set, at random places
  // on the table around the placement circle, with a random turn. None touches the
  // circle (its side at least kPlacementGapM outside it: the target's place stays free
  // wherever the target is) nor another distractor; none stands in the approach corridor
  // from the arm's base to `target` (half-width sim.yaml distractors.corridor_half_width_m
  // plus its radius: the approach comes along that line); each is within
  // distractors.ring_m of the circle and on the table top. Call after placeObject: the
  // target and its draws are unchanged. Bases in the order given; throws naming the
  // object that does not fit.
  std::vector<Eigen::Vector3d> placeDistractors(const std::vector<std::string>& names, const Eigen::Vector3d& target);
  // Pan and tilt, set directly (a kinematic pose; the actuators follow).
  void setPanTilt(double pan_rad, double tilt_rad);
  // One RGB-D frame from the sensor (noise from the cell's generator): render then addSensorNoise.
  RgbdFrame grab(bool with_noise = true);
  // The noise-free frame of the world as it is now, stamped now with the camera's pose now.
  RgbdFrame render();
  // The depth sensor model (sim.yaml sensor) applied to a rendered frame.
  void addSensorNoise(RgbdFrame& f);
  // The placed `objects` as the camera sees them now (renders a noise-free depth
  // image; draws nothing from the generator). Throws naming an unknown object.
  std::vector<ObjectInView> objectsInView(const std::vector<std::string>& objects);

 private:
  SimConfig cfg_;
  ObjectCatalog objects_;
  MujocoWorld world_;
  std::mt19937_64 rng_;
  int camera_;
};

// The simulated camera as an RgbdCamera. Without a clock, or with a clock of no latency and
// free compute (the lock-step of tests): each grab advances the simulation by one frame
// period and renders. Otherwise frames are exposed at every period of the sensor's rate as
// the physics passes it (sim_clock.h: also while the controller computes) and delivered
// `camera_latency_s` after their exposure, stamped with it; a grab returns the newest frame
// delivered by now that it has not returned yet (older ones are dropped, as a driver's
// queue of one does), or waits for the next one.
class SimCamera : public RgbdCamera {
 public:
  explicit SimCamera(SimCell& cell, SimClock* clock = nullptr);
  ~SimCamera() override;
  SimCamera(const SimCamera&) = delete;
  SimCamera& operator=(const SimCamera&) = delete;
  RgbdFrame grab() override;
  std::string name() const override;
  int framesExposed() const { return exposed_count_; }  // rendered at their exposure (not skipped)

 private:
  bool lockStep() const;
  double tickTime(long k) const { return double(k) * period_s_; }
  void expose();  // before every physics step: renders the frame whose exposure time has come
  SimCell& cell_;
  SimClock* clock_;
  double period_s_;
  long next_tick_ = 0;
  int hook_ = -1, exposed_count_ = 0;
  std::deque<RgbdFrame> exposed_;  // rendered, not yet delivered, oldest first
};

}  // namespace vsgrasp
