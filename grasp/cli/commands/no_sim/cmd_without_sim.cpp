// A vsgrasp built with VSGRASP_WITH_SIM=OFF: the simulation's commands exist
// and say why they cannot run, instead of "unknown subcommand".
#include "command_registry.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp::cli {

namespace {

CommandSetup unavailable(const std::string& path) {
  return [path](CLI::App& cmd) -> CommonOptions* {
    cmd.allow_extras();
    cmd.callback([path] {
      throw Error(path + ": this vsgrasp was built without the MuJoCo simulation (VSGRASP_WITH_SIM=OFF)");
    });
    return nullptr;
  };
}

const std::string kNeedsSim = " (needs VSGRASP_WITH_SIM=ON)";
const CommandRegistration kNoSim{{"sim", "The MuJoCo simulation of the robot, camera and objects" + kNeedsSim},
                                 unavailable("sim")};
const CommandRegistration kNoGrasp{{"grasp", "One grasp trial on the simulated work cell" + kNeedsSim},
                                   unavailable("grasp")};
const CommandRegistration kNoSession{
    {"session", "Consecutive grasps in one simulated world, with the online camera-arm calibration" + kNeedsSim},
    unavailable("session")};
const CommandRegistration kNoBenchSim{{"bench sim", "Simulation speed" + kNeedsSim}, unavailable("bench sim")};
const CommandRegistration kNoBenchPerception{{"bench perception", "Perception loop on simulated frames" + kNeedsSim},
                                             unavailable("bench perception")};
const CommandRegistration kNoBenchSoak{
    {"bench soak", "The perception loop for many simulated frames in one process" + kNeedsSim},
    unavailable("bench soak")};
const CommandRegistration kNoBenchFaults{{"bench faults", "Each injected fault over N simulated trials" + kNeedsSim},
                                         unavailable("bench faults")};

}  // namespace

}  // namespace vsgrasp::cli
