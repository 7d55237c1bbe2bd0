#include "vsgrasp/sim/sim_cell.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/sim/scene_models.h"

namespace vsgrasp {

namespace {
// The pan body (base frame = world: it hangs from the world body) and the mast (the
// cylinder of the unrotated platform) under it, moved to a method profile's pan axis;
// untouched when equal.
void moveMount(MujocoWorld& w, const Eigen::Vector3d& axis) {
  mjModel* m = w.model();
  double* pan = m->body_pos + 3 * w.bodyId("pan");
  if (Eigen::Map<const Eigen::Vector3d>(pan) == axis) return;
  Eigen::Map<Eigen::Vector3d> moved(pan);
  moved = axis;
  const int body = w.bodyId("platform");
  int mast = -1;
  for (int g = 0; g < m->ngeom; ++g)
    if (m->geom_bodyid[g] == body && m->geom_type[g] == mjGEOM_CYLINDER) mast = g;
  if (mast < 0) throw Error("sim: the scene's platform has no mast (cylinder) to move with the pan-tilt");
  const double* platform = m->body_pos + 3 * body;
  m->geom_pos[3 * mast] = axis.x() - platform[0];
  m->geom_pos[3 * mast + 1] = axis.y() - platform[1];
}
}  // namespace

SimCell::SimCell(const SimConfig& c, const ObjectCatalog& objects, std::uint64_t seed)
    : cfg_(c), objects_(objects), world_(c.scene_path), rng_(seed), camera_(world_.cameraId(c.camera)) {
  refuseSceneMismatches(c.scene_path, "objects.yaml", sceneObjectMismatches(world_, objects));
  if (c.pan_axis_m) moveMount(world_, *c.pan_axis_m);
  // The arm at its home pose, as at the start of every trial.
  for (int i = 0; i < kArmJoints; ++i) {
    const int j = world_.jointId(kArmJointNames[i]);
    world_.data()->qpos[world_.model()->jnt_qposadr[j]] = c.arm_home_rad[i];
    world_.data()->ctrl[world_.actuatorId(kArmActuatorNames[i])] = c.arm_home_rad[i];
  }
  setPanTilt(c.pan_home_rad, c.tilt_home_rad);
}

namespace {
void setFreeBody(mjModel* m, mjData* d, int joint, const Eigen::Vector3d& p, double yaw) {
  const int a = m->jnt_qposadr[joint], v = m->jnt_dofadr[joint];
  d->qpos[a] = p.x(), d->qpos[a + 1] = p.y(), d->qpos[a + 2] = p.z();
  d->qpos[a + 3] = std::cos(yaw / 2), d->qpos[a + 4] = 0, d->qpos[a + 5] = 0, d->qpos[a + 6] = std::sin(yaw / 2);
  for (int i = 0; i < 6; ++i) d->qvel[v + i] = 0;
}
}  // namespace

Eigen::Vector3d SimCell::placeObject(const std::string& name) { return placeObjects({name}).front(); }

std::vector<Eigen::Vector3d> SimCell::placeObjects(const std::vector<std::string>& names) {
  if (names.empty()) throw Error("sim: no object to place");
  std::vector<double> radius;
  for (std::size_t i = 0; i < names.size(); ++i) {
    radius.push_back(objects_.find(names[i]).diameter_m / 2);  // throws listing the known names
    for (std::size_t j = 0; j < i; ++j)
      if (names[j] == names[i]) throw Error("sim: object '" + names[i] + "' listed twice");
  }
  mjModel* m = world_.model();
  mjData* d = world_.data();
  // Draws, per object in order: radius, angle (again while it overlaps one
  // already placed), yaw; one object draws exactly as a trial always did.
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> placed;
  std::vector<double> yaw;
  for (std::size_t i = 0; i < names.size(); ++i) {
    bool free = false;
    for (int attempt = 0; attempt < 1000 && !free; ++attempt) {
      const double r = cfg_.placement_diameter_m / 2 * std::sqrt(u(rng_)), a = 2 * M_PI * u(rng_);
      const Eigen::Vector3d p(cfg_.placement_centre_m.x() + r * std::cos(a),
                              cfg_.placement_centre_m.y() + r * std::sin(a), cfg_.table_height_m);
      free = true;
      for (std::size_t j = 0; j < placed.size() && free; ++j)
        free = (p - placed[j]).head<2>().norm() >= radius[i] + radius[j] + kPlacementGapM;
      if (free) placed.push_back(p);
    }
    if (!free)
      throw Error("sim: objects do not fit side by side in the " + std::to_string(cfg_.placement_diameter_m) +
                  " m placement circle (at '" + names[i] + "')");
    yaw.push_back(2 * M_PI * u(rng_));
  }
  int parked = 0;
  for (const ObjectSpec& o : objects_.objects) {
    const int j = mj_name2id(m, mjOBJ_JOINT, o.name.c_str());
    if (j < 0) throw Error(cfg_.scene_path + ": the scene has no free joint for object '" + o.name + "'");
    const auto it = std::find(names.begin(), names.end(), o.name);
    if (it != names.end()) {
      const std::size_t i = std::size_t(it - names.begin());
      setFreeBody(m, d, j, placed[i] + Eigen::Vector3d(0, 0, 0.001), yaw[i]);
    } else {
      setFreeBody(m, d, j, cfg_.park_m + Eigen::Vector3d(0, 0.5 * parked++, 0), 0.0);
    }
  }
  mj_forward(m, d);
  return placed;
}

std::vector<Eigen::Vector3d> SimCell::placeDistractors(const std::vector<std::string>& names,
                                                       const Eigen::Vector3d& target) {
  mjModel* m = world_.model();
  mjData* d = world_.data();
  const int top = mj_name2id(m, mjOBJ_GEOM, "table_top");
  if (top < 0) throw Error(cfg_.scene_path + ": no geom 'table_top' to place distractors on");
  const Eigen::Vector2d table_c(d->geom_xpos[3 * top], d->geom_xpos[3 * top + 1]);
  const Eigen::Vector2d table_h(m->geom_size[3 * top], m->geom_size[3 * top + 1]);  // half sizes (axis-aligned)
  const Eigen::Vector2d centre = cfg_.placement_centre_m, to_target = target.head<2>();
  const double circle_r = cfg_.placement_diameter_m / 2;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> placed;
  std::vector<double> radius;
  for (const std::string& name : names) {
    const double r = objects_.find(name).diameter_m / 2;
    const double inner = circle_r + r + kPlacementGapM, outer = circle_r + cfg_.distractor_ring_m;
    if (outer <= inner) throw Error("sim: distractors.ring_m leaves no room for '" + name + "' around the circle");
    bool free = false;
    for (int attempt = 0; attempt < 2000 && !free; ++attempt) {
      const double rho = std::sqrt(inner * inner + u(rng_) * (outer * outer - inner * inner)), a = 2 * M_PI * u(rng_);
      const Eigen::Vector2d p = centre + rho * Eigen::Vector2d(std::cos(a), std::sin(a));
      // Distance to the segment from the base (origin) to the target.
      const double s = std::clamp(p.dot(to_target) / to_target.squaredNorm(), 0.0, 1.0);
      free = (p - s * to_target).norm() >= cfg_.distractor_corridor_half_width_m + r &&
             ((p - table_c).array().abs() <= table_h.array() - r).all();
      for (std::size_t j = 0; j < placed.size() && free; ++j)
        free = (p - placed[j].head<2>()).norm() >= r + radius[j] + kPlacementGapM;
      if (free) placed.emplace_back(p.x(), p.y(), cfg_.table_height_m), radius.push_back(r);
    }
    if (!free) throw Error("sim: no free place on the table for distractor '" + name + "'");
    const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (j < 0) throw Error(cfg_.scene_path + ": the scene has no free joint for object '" + name + "'");
    setFreeBody(m, d, j, placed.back() + Eigen::Vector3d(0, 0, 0.001), 2 * M_PI * u(rng_));
  }
  mj_forward(m, d);
  return placed;
}

void SimCell::setPanTilt(double pan, double tilt) {
  mjModel* m = world_.model();
  mjData* d = world_.data();
  d->qpos[m->jnt_qposadr[world_.jointId("pan")]] = pan;
  d->qpos[m->jnt_qposadr[world_.jointId("tilt")]] = tilt;
  d->ctrl[world_.actuatorId("pan")] = pan;
  d->ctrl[world_.actuatorId("tilt")] = tilt;
  mj_forward(m, d);
}

RgbdFrame SimCell::render() {
  RgbdFrame f;
  world_.render(camera_, f.color, f.depth);
  f.intrinsics = world_.intrinsics(camera_);
  f.T_base_camera = world_.cameraPose(camera_);
  f.pose_known = true;
  f.stamp_s = world_.time();
  f.frame_id = "rgbd_optical";
  return f;
}

void SimCell::addSensorNoise(RgbdFrame& f) {
  if (cfg_.sensor_model == DepthSensorKind::active_stereo)
    applyActiveStereoModel(f.depth, f.color, f.intrinsics, cfg_.active_stereo, rng_);
  else
    applyDepthSensorModel(f.depth, f.intrinsics, cfg_.sensor, rng_);
}

RgbdFrame SimCell::grab(bool with_noise) {
  RgbdFrame f = render();
  if (with_noise) addSensorNoise(f);
  return f;
}

namespace {
// Points of a cylinder's side and top facing a camera at the origin (its
// optical frame), about `step_m` apart.
std::vector<Eigen::Vector3d> facingSurface(const ObjectInView& o, double step_m) {
  const Eigen::Vector3d a = o.axis;
  Eigen::Vector3d u = a.unitOrthogonal(), v = a.cross(u);
  std::vector<Eigen::Vector3d> points;
  const int around = std::max(8, int(std::ceil(2 * M_PI * o.radius_m / step_m)));
  const int along = std::max(2, int(std::ceil(o.height_m / step_m)));
  for (int i = 0; i < around; ++i) {
    const double t = 2 * M_PI * i / around;
    const Eigen::Vector3d n = std::cos(t) * u + std::sin(t) * v;
    for (int k = 0; k <= along; ++k) {
      const Eigen::Vector3d p = o.base_m + o.height_m * k / along * a + o.radius_m * n;
      if (n.dot(-p) > 0) points.push_back(p);
    }
  }
  const Eigen::Vector3d top = o.base_m + o.height_m * a;
  if (a.dot(-top) > 0)
    for (double x = -o.radius_m; x <= o.radius_m; x += step_m)
      for (double y = -o.radius_m; y <= o.radius_m; y += step_m)
        if (x * x + y * y <= o.radius_m * o.radius_m) points.push_back(top + x * u + y * v);
  return points;
}
}  // namespace

std::vector<ObjectInView> SimCell::objectsInView(const std::vector<std::string>& names) {
  const RgbdFrame f = grab(false);
  const Eigen::Isometry3d T_camera_world = f.T_base_camera.inverse();
  mjModel* m = world_.model();
  std::vector<ObjectInView> views;
  for (const std::string& name : names) {
    const ObjectSpec& spec = objects_.find(name);  // throws listing the known names
    const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (j < 0) throw Error(cfg_.scene_path + ": the scene has no free joint for object '" + name + "'");
    const int body = m->jnt_bodyid[j];
    ObjectInView o;
    o.name = name;
    o.radius_m = spec.diameter_m / 2;
    o.height_m = spec.height_m;
    o.base_m = T_camera_world * world_.bodyPosition(body);  // its frame sits at the base's centre
    o.axis = T_camera_world.linear() * (world_.bodyOrientation(body) * Eigen::Vector3d::UnitZ());
    // Seen where the rendered surface is the object's own: within 1 cm of the
    // point, more than the 2 mm grid and the pixel's footprint at a side's edge.
    int facing = 0, seen = 0;
    std::vector<char> pixel_seen(std::size_t(f.width()) * f.height(), 0);
    for (const Eigen::Vector3d& p : facingSurface(o, 0.002)) {
      const Eigen::Vector2d px = f.intrinsics.project(p);
      const int c = int(std::lround(px.x())), r = int(std::lround(px.y()));
      ++facing;
      if (p.z() <= 0 || c < 0 || r < 0 || c >= f.width() || r >= f.height()) continue;
      const float d = f.depth.at<float>(r, c);
      if (std::isfinite(d) && std::abs(d - p.z()) < 0.01) ++seen, pixel_seen[std::size_t(r) * f.width() + c] = 1;
    }
    o.visible_fraction = facing ? double(seen) / facing : 0.0;
    o.visible_px = int(std::count(pixel_seen.begin(), pixel_seen.end(), 1));
    views.push_back(o);
  }
  return views;
}

std::string SimCamera::name() const {
  return cell_.config().sensor_model == DepthSensorKind::active_stereo
             ? "simulated RealSense D4xx-like active stereo (MuJoCo)"
             : "simulated Xtion PRO LIVE (MuJoCo)";
}

SimCamera::SimCamera(SimCell& cell, SimClock* clock)
    : cell_(cell), clock_(clock), period_s_(1.0 / cell.config().rate_hz) {
  if (lockStep()) return;
  next_tick_ = long(std::floor(cell_.world().time() / period_s_)) + 1;
  hook_ = cell_.world().addPreStep([this] { expose(); });
}

SimCamera::~SimCamera() {
  if (hook_ >= 0) cell_.world().removePreStep(hook_);
}

bool SimCamera::lockStep() const {
  return !clock_ || (clock_->params().camera_latency_s <= 0 && clock_->params().compute == ComputeTime::free);
}

void SimCamera::expose() {
  MujocoWorld& w = cell_.world();
  const double half_step = w.timestep() / 2, latency = clock_->params().camera_latency_s;
  while (w.time() + half_step >= tickTime(next_tick_)) {
    const long k = next_tick_++;
    // Moot when its successor is delivered before this advance ends: no grab can return it.
    if (tickTime(k + 1) + latency <= clock_->advancingTo() + half_step) continue;
    exposed_.push_back(cell_.render());
    ++exposed_count_;
  }
}

RgbdFrame SimCamera::grab() {
  MujocoWorld& w = cell_.world();
  if (lockStep()) {
    const int steps = std::max(1, int(std::lround(period_s_ / w.timestep())));
    SimClock::Call call(clock_);
    w.step(steps);
    return cell_.grab(true);
  }
  SimClock::Call call(clock_);  // first, the time the controller took
  clock_->endStep();
  const double latency = clock_->params().camera_latency_s, half_step = w.timestep() / 2;
  for (;;) {
    std::size_t delivered = 0;  // how many of the exposed frames have reached the driver
    while (delivered < exposed_.size() && exposed_[delivered].stamp_s + latency <= w.time() + half_step) ++delivered;
    if (delivered > 0) {
      RgbdFrame f = std::move(exposed_[delivered - 1]);
      exposed_.erase(exposed_.begin(), exposed_.begin() + long(delivered));
      cell_.addSensorNoise(f);
      return f;
    }
    const double next = (exposed_.empty() ? tickTime(next_tick_) : exposed_.front().stamp_s) + latency;
    clock_->advanceTo(std::max(next, w.time() + w.timestep()));
  }
}

}  // namespace vsgrasp
