// `vsgrasp bench dynamixel [--seconds S]`: the Dynamixel pan-tilt driver's
// control-loop rate. A simulated bus of two X-series servos on a
// pseudo-terminal (ServoBusSimulator, 1 Mbit/s nominal with the wire time of
// each packet modelled) runs command (Sync Write) -> state (Sync Read) round
// trips for S seconds; prints the rate, the median and p99 round trip, the
// packets the simulated servos received and whether the >= 100 Hz target of
// the camera-rate servo loop is met.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <vector>

#include "bench_stats.h"
#include "command_registry.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/dynamixel/dynamixel_pan_tilt.h"
#include "vsgrasp/dynamixel/servo_bus_simulator.h"

namespace vsgrasp::cli {

namespace {

constexpr double kTargetHz = 100;

struct BenchDynamixelOptions {
  double seconds = 3;
};

void runBenchDynamixel(const BenchDynamixelOptions& o) {
  dynamixel::ServoBusSimulatorOptions bus;
  bus.baud_bps = 1000000;
  dynamixel::ServoBusSimulator sim({{1}, {2}}, bus);
  dynamixel::DynamixelPanTiltConfig c;  // the defaults of configs/pan_tilt_dynamixel.yaml but the port
  c.port = sim.port();
  c.baud_bps = bus.baud_bps;
  dynamixel::DynamixelPanTilt pt(c);
  pt.configure();
  pt.activate();

  std::vector<double> rtt_ms;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds));
  for (auto now = start; now < end; now = Clock::now()) {
    const double t = std::chrono::duration<double>(now - start).count();
    const auto t0 = Clock::now();
    pt.command(0.8 * std::sin(2 * t), 0.4 * std::sin(3 * t));  // a slow sweep: the servos keep moving
    const PanTiltState s = pt.state();
    const auto t1 = Clock::now();
    if (!s.fault.empty()) throw Error("bench dynamixel: " + s.fault);
    rtt_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  pt.deactivate();
  if (rtt_ms.empty()) throw Error("bench dynamixel: no round trip completed");

  const double rate_hz = rtt_ms.size() / elapsed_s;
  const auto st = pt.statistics();
  std::printf("bench dynamixel: 2 simulated X-series servos on %s, %u bit/s nominal (wire time modelled)\n",
              sim.port().c_str(), bus.baud_bps);
  std::printf("round trips (Sync Write + Sync Read): %zu in %.2f s\n", rtt_ms.size(), elapsed_s);
  std::printf("rate: %.1f Hz\n", rate_hz);
  std::printf("round trip: median %.3f ms, p99 %.3f ms\n", nearestRankQuantile(rtt_ms, 0.5),
              nearestRankQuantile(rtt_ms, 0.99));
  std::printf("retries: %zu, failed transactions: %zu\n", st.retries, st.failures);
  std::printf("bus: %zu instruction packets received, %zu rejected\n", sim.instructionsReceived(),
              sim.rejectedPackets());
  std::printf("target >= %.0f Hz: %s\n", kTargetHz, rate_hz >= kTargetHz ? "met" : "NOT met");
}

}  // namespace

const CommandRegistration kBenchDynamixelCommand{
    {"bench dynamixel", "Dynamixel pan-tilt round-trip rate on a simulated servo bus (pty)", 0},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<BenchDynamixelOptions>();
      cmd->add_option("--seconds", o->seconds, "how long to run")->check(CLI::Range(0.1, 600.0))->capture_default_str();
      cmd->callback([o] { runBenchDynamixel(*o); });
      return nullptr;
    }};

}  // namespace vsgrasp::cli
