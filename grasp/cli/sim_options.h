#pragma once
// What the simulation commands share (built with VSGRASP_WITH_SIM only).
#include <string>

#include "vsgrasp/sim/sim_config.h"

namespace vsgrasp::cli {

// sim.yaml with the command line's overrides: --scene (a path as given) and --sensor.
SimConfig simConfigWith(const std::string& config_dir, const std::string& scene, const std::string& sensor);

constexpr const char* kWorldHelp =
    "simulated conditions: paper | harsh (configs/worlds/NAME.yaml: arm error model, judge), or a world file";

constexpr const char* kSensorHelp =
    "sim: depth sensor model instead of sim.yaml's sensor.model: structured_light (xtion) | active_stereo (d4xx)";

}  // namespace vsgrasp::cli
