#include "vsgrasp/sim/scene_models.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <sstream>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/sim/mujoco_world.h"

namespace vsgrasp {

namespace {

// MJCF numbers are written with a few digits: 1e-6 m (or kg) is a real disagreement.
constexpr double kTolerance = 1e-6;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void expectNear(std::vector<std::string>& out, const std::string& what, double scene, double config) {
  if (std::abs(scene - config) > kTolerance) out.push_back(what + ": scene " + num(scene) + ", config " + num(config));
}

bool collides(const mjModel* m, int g) { return m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0; }

void checkObject(const mjModel* m, const ObjectSpec& o, std::vector<std::string>& out) {
  const int body = mj_name2id(m, mjOBJ_BODY, o.name.c_str());
  const int joint = mj_name2id(m, mjOBJ_JOINT, o.name.c_str());
  if (body < 0) return out.push_back(o.name + ": no body of that name");
  if (joint < 0 || m->jnt_type[joint] != mjJNT_FREE || m->jnt_bodyid[joint] != body)
    out.push_back(o.name + ": no free joint of that name on its body");
  const double r = o.diameter_m / 2, half_h = o.height_m / 2;
  int cylinders = 0, meshes = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] != body) continue;
    if (m->geom_type[g] == mjGEOM_CYLINDER && collides(m, g)) {
      ++cylinders;
      expectNear(out, o.name + " collision cylinder radius (m)", m->geom_size[3 * g], r);
      expectNear(out, o.name + " collision cylinder half height (m)", m->geom_size[3 * g + 1], half_h);
      expectNear(out, o.name + " collision cylinder centre height (m)", m->geom_pos[3 * g + 2], half_h);
    } else if (m->geom_type[g] == mjGEOM_MESH) {
      ++meshes;
      // The compiled mesh is centred on its box; MuJoCo 2.2's bounding radius of a mesh is that
      // box's half diagonal: sqrt(r^2 + r^2 + (h/2)^2) for a cylinder of radius r, height h.
      expectNear(out, o.name + " visual mesh bounding radius (m)", m->geom_rbound[g],
                 std::sqrt(2 * r * r + half_h * half_h));
    }
  }
  if (cylinders != 1) out.push_back(o.name + ": " + std::to_string(cylinders) + " collision cylinders, not 1");
  if (meshes != 1) out.push_back(o.name + ": " + std::to_string(meshes) + " visual meshes, not 1");
  expectNear(out, o.name + " mass (kg)", m->body_mass[body], o.mass_kg);
}

}  // namespace

std::vector<std::string> sceneObjectMismatches(const MujocoWorld& world, const ObjectCatalog& objects) {
  const mjModel* m = world.model();
  std::vector<std::string> out;
  for (const ObjectSpec& o : objects.objects) checkObject(m, o, out);
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_FREE) continue;
    const char* name = mj_id2name(m, mjOBJ_BODY, m->jnt_bodyid[j]);
    bool known = false;
    for (const ObjectSpec& o : objects.objects) known = known || (name && o.name == name);
    if (!known)
      out.push_back(std::string(name ? name : "(unnamed)") + ": a free body that is no object of the catalog");
  }
  return out;
}

std::vector<std::string> sceneGripperMismatches(const MujocoWorld& world, const GripperGeometry& g) {
  const mjModel* m = world.model();
  std::vector<std::string> out;
  for (const char* finger : {"finger_left", "finger_right"}) {
    const int j = mj_name2id(m, mjOBJ_JOINT, finger), geom = mj_name2id(m, mjOBJ_GEOM, finger);
    if (j < 0 || m->jnt_type[j] != mjJNT_SLIDE) {
      out.push_back(std::string(finger) + ": no slide joint of that name");
      continue;
    }
    if (geom < 0 || m->geom_type[geom] != mjGEOM_BOX) {
      out.push_back(std::string(finger) + ": no box geom of that name");
      continue;
    }
    const std::string f = finger;
    expectNear(out, f + " travel from open, lower end (m)", m->jnt_range[2 * j], 0.0);
    expectNear(out, f + " travel from open, upper end (m): max_opening_m / 2", m->jnt_range[2 * j + 1],
               g.max_opening_m / 2);
    expectNear(out, f + " width (m): finger_width_m", 2 * m->geom_size[3 * geom], g.finger_width_m);
    expectNear(out, f + " thickness (m): finger_thickness_m", 2 * m->geom_size[3 * geom + 1], g.finger_thickness_m);
    expectNear(out, f + " length (m): finger_length_m", 2 * m->geom_size[3 * geom + 2], g.finger_length_m);
    expectNear(out, f + " centre off the middle when open (m): width_m / 2", std::abs(m->geom_pos[3 * geom]),
               g.width_m / 2);
  }
  return out;
}

void refuseSceneMismatches(const std::string& scene, const std::string& config,
                           const std::vector<std::string>& mismatches) {
  if (mismatches.empty()) return;
  std::string list;
  for (const std::string& s : mismatches) list += "\n  " + s;
  throw Error(scene + ": the scene disagrees with " + config + ":" + list);
}

}  // namespace vsgrasp
