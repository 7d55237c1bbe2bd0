#pragma once
// Sub-commands of the `vsgrasp` command-line tool. Each registers itself on
// the CLI11 app; the callback runs the command and throws vsgrasp::Error on
// bad input (main prints it and exits 1).
#include <CLI/CLI.hpp>

namespace vsgrasp::cli {

void addInfoCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);
void addSegmentCommand(CLI::App& app);
void addBenchSegmentCommand(CLI::App& bench);
void addBenchReadCommand(CLI::App& bench);
void addFeaturesCommand(CLI::App& app);
void addBenchFeaturesCommand(CLI::App& bench);
void addDbCommand(CLI::App& app);
void addDetectCommand(CLI::App& app);
void addBenchDbCommand(CLI::App& bench);
void addSimCommand(CLI::App& app);
void addRecordCommand(CLI::App& app);
void addBenchSimCommand(CLI::App& bench);
void addGraspCommand(CLI::App& app);
void addBenchPerceptionCommand(CLI::App& bench);
void addBenchSoakCommand(CLI::App& bench);
void addBenchKinematicsCommand(CLI::App& bench);
void addBenchFaultsCommand(CLI::App& bench);
void addBenchDynamixelCommand(CLI::App& bench);
void addPanTiltCommand(CLI::App& app);
void addTrialsCommand(CLI::App& app);
void addReportCommand(CLI::App& app);
void addRosCommand(CLI::App& app);     // VSGRASP_WITH_ROS only
void addRosSimCommand(CLI::App& app);  // VSGRASP_WITH_ROS and VSGRASP_WITH_SIM only
// Built without the simulation: the simulation's commands say so instead.
void addWithoutSimCommands(CLI::App& app, CLI::App& bench);

// This program's path (/proc/self/exe), for commands that run it as child processes
// (trials, bench faults). Throws vsgrasp::Error when it cannot be read.
std::string selfExecutable();

constexpr const char* kFaultsHelp =
    "fault injection SPEC through the driver interfaces, e.g. drop=0.3,freeze=0.01:1 (grasp/include/vsgrasp/grasp/"
    "fault_injection.h: drop, freeze, late, nan, nan_patch, pan_tilt_stall, arm_short, arm_late, camera_dies, "
    "arm_fails); none: no faults; default grasp.yaml's faults";

constexpr const char* kProfileHelp =
    "method profile: vsgrasp (ours, every extension) | paper (the paper's method as written) | a path to a profile "
    "YAML file (see configs/profiles/)";

}  // namespace vsgrasp::cli
