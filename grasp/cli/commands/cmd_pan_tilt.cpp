// `vsgrasp pan-tilt [--config FILE] [--goto PAN,TILT] [--simulated-bus]`:
// bring up the Dynamixel pan-tilt mount on its own, before any grasp: the
// driver's lifecycle (configure: ping both servos; activate: torque on),
// one move with its stamped states printed until it arrives, then torque off.
// With --simulated-bus the same driver runs against ServoBusSimulator on a
// pseudo-terminal (the config's IDs and baud rate; its port is replaced).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "command_registry.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/dynamixel/dynamixel_pan_tilt.h"
#include "vsgrasp/dynamixel/servo_bus_simulator.h"

namespace vsgrasp::cli {

namespace {

struct PanTiltOptions {
  std::string config;
  std::vector<double> goto_rad;
  double tolerance_rad = 0.01;
  double print_period_s = 0.1;
  bool simulated_bus = false;
};

void printState(const char* what, const PanTiltState& s, double t0_s) {
  std::printf("%-9s t %7.3f s  measured pan %+.4f tilt %+.4f rad  commanded pan %+.4f tilt %+.4f rad\n", what,
              s.stamp_s - t0_s, s.measured.x(), s.measured.y(), s.commanded.x(), s.commanded.y());
}

void runPanTilt(const PanTiltOptions& o) {
  dynamixel::DynamixelPanTiltConfig c = dynamixel::loadDynamixelPanTiltConfig(o.config);
  std::optional<dynamixel::ServoBusSimulator> sim;
  if (o.simulated_bus) {
    dynamixel::ServoBusSimulatorOptions bus;
    bus.baud_bps = c.baud_bps;
    sim.emplace(std::vector<dynamixel::SimulatedServo>{{std::uint8_t(c.pan.id)}, {std::uint8_t(c.tilt.id)}}, bus);
    c.port = sim->port();
    std::printf("simulated bus: servos %d (pan) and %d (tilt) on %s, %u bit/s\n", c.pan.id, c.tilt.id, c.port.c_str(),
                c.baud_bps);
  }
  dynamixel::DynamixelPanTilt pt(c);
  pt.configure();
  pt.activate();
  PanTiltState s = pt.state();
  const double t0 = s.stamp_s;
  printState("active", s, t0);
  if (!o.goto_rad.empty()) {
    pt.command(o.goto_rad[0], o.goto_rad[1]);
    const Eigen::Vector2d goal = pt.state().commanded;  // clipped to the limits
    // Time to arrive at the profile velocity, plus 2 s for acceleration and settling.
    const double limit_s = (goal - s.measured).cwiseAbs().maxCoeff() / c.profile_velocity_rad_s + 2.0;
    double next_print = 0;
    for (;;) {
      s = pt.state();
      if (!s.fault.empty()) throw Error(s.fault);
      const double t = s.stamp_s - t0;
      const bool arrived = (s.measured - goal).cwiseAbs().maxCoeff() <= o.tolerance_rad;
      if (t >= next_print || arrived) printState("moving", s, t0), next_print = t + o.print_period_s;
      if (arrived) {
        std::printf("arrived within %.3f rad after %.2f s\n", o.tolerance_rad, t);
        break;
      }
      if (t > limit_s) {
        pt.stop();
        throw Error(pt.name() + ": did not arrive within " + std::to_string(o.tolerance_rad) + " rad of the goal in " +
                    std::to_string(limit_s) + " s (stopped where it was)");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  pt.deactivate();
  std::printf("torque off\n");
}

}  // namespace

const CommandRegistration kPanTiltCommand{
    {"pan-tilt", "Bring up the Dynamixel pan-tilt mount: ping, torque on, one move, torque off", 0},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<PanTiltOptions>();
      o->config = defaultConfigDir() + "/pan_tilt_dynamixel.yaml";
      cmd->add_option("--config", o->config, "the mount's config (port, baud, IDs, zero ticks, limits)")
          ->capture_default_str();
      cmd->add_option("--goto", o->goto_rad, "move to PAN,TILT (rad; clipped to the config's limits)")
          ->delimiter(',')
          ->expected(2);
      cmd->add_option("--tolerance", o->tolerance_rad, "rad, arrived when both axes are this close")
          ->check(CLI::Range(0.001, 0.5))
          ->capture_default_str();
      cmd->add_flag("--simulated-bus", o->simulated_bus,
                    "drive a simulated bus on a pseudo-terminal instead of the config's port (no hardware)");
      cmd->callback([o] {
        for (const double v : o->goto_rad)
          if (!std::isfinite(v)) throw Error("--goto: not a finite angle");
        runPanTilt(*o);
      });
      return nullptr;
    }};

}  // namespace vsgrasp::cli
