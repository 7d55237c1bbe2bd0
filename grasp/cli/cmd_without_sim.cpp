// A vsgrasp built with VSGRASP_WITH_SIM=OFF: the simulation's commands exist
// and say why they cannot run, instead of "unknown subcommand".
#include "commands.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp::cli {

namespace {
void unavailable(CLI::App& parent, const std::string& name, const std::string& what) {
  auto* cmd = parent.add_subcommand(name, what + " (needs VSGRASP_WITH_SIM=ON)");
  cmd->allow_extras();
  cmd->callback([name] {
    throw Error(name + ": this vsgrasp was built without the MuJoCo simulation (VSGRASP_WITH_SIM=OFF)");
  });
}
}  // namespace

void addWithoutSimCommands(CLI::App& app, CLI::App& bench) {
  unavailable(app, "sim", "The MuJoCo simulation of the robot, camera and objects");
  unavailable(app, "grasp", "One grasp trial on the simulated work cell");
  unavailable(bench, "sim", "Simulation speed");
  unavailable(bench, "perception", "Perception loop on simulated frames");
  unavailable(bench, "soak", "The perception loop for many simulated frames in one process");
  unavailable(bench, "faults", "Each injected fault over N simulated trials");
}

}  // namespace vsgrasp::cli
