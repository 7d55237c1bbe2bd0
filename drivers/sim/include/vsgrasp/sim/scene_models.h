#pragma once
// The simulated scene against the configs it must agree with. MuJoCo needs each
// object's and the gripper's geometry in its model, so the MJCF
// (configs/sim/grasp_scene.xml) carries them too; configs/objects.yaml and
// configs/robot.yaml are the source, and these checks refuse a scene edited apart
// from them. Each returns one line per disagreement (empty: none).
#include <string>
#include <vector>

#include "vsgrasp/clouds/catalog.h"

namespace vsgrasp {

class MujocoWorld;

// Every object of `objects` is a body of its name with a free joint of its name, a
// collision cylinder of its diameter and height standing on the body's origin, the
// body's mass its mass_kg (the visual mesh adds none), and a visual mesh of its size;
// every free body of the scene is an object of the catalog.
std::vector<std::string> sceneObjectMismatches(const MujocoWorld& world, const ObjectCatalog& objects);

// The fingers (joints and geoms finger_left, finger_right): each slides over [0,
// max_opening_m / 2]; boxes of finger_width_m x finger_thickness_m x finger_length_m,
// their centres width_m apart when open.
std::vector<std::string> sceneGripperMismatches(const MujocoWorld& world, const GripperGeometry& gripper);

// Throws vsgrasp::Error naming the scene file and listing `mismatches` (if any).
void refuseSceneMismatches(const std::string& scene, const std::string& config,
                           const std::vector<std::string>& mismatches);

}  // namespace vsgrasp
