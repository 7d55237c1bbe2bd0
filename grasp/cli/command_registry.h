#pragma once
// The `vsgrasp` commands register themselves, each in its own file:
//
//   struct SegmentOptions : CommonOptions { ... };        // its own options
//   const CommandRegistration kSegmentCommand{
//       {"segment", "Regions of interest from depth edges", kConfigDir | kJson | kFrameSource},
//       [](CLI::App& cmd) -> CommonOptions* {
//         auto o = std::make_shared<SegmentOptions>();
//         cmd.add_option(...);                              // the command's own options
//         cmd.callback([o] { runSegment(*o); });
//         return o.get();                                   // the registry adds the common ones to it
//       }};
//
// A path of two words ("bench segment") puts the command under a group; a
// registration without a setup is a group (its summary for --help). main()
// builds the command line from the registry (addRegisteredCommands); adding a
// command touches its own file and CMake's source list only.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <string>

#include "vsgrasp/clouds/frame_source.h"

namespace vsgrasp::cli {

// Options shared by many commands, declared once (command_registry.cpp) on
// every command that asks for them in its CommandInfo.
struct CommonOptions {
  std::string config_dir;      // --config-dir: the YAML configs (default: defaultConfigDir())
  bool json = false;           // --json: print the result as one JSON object (printResult)
  std::string organise;        // --organise: unorganised PCD re-projection (frame_options.h)
  std::string topic;           // --topic: a ROS bag's stream
  std::string camera_profile;  // --camera-profile: empty = perception.yaml's roi.camera_profile
  std::string object;          // --object: once parsed, objects.yaml's default_object when not given
  // The frame-source options of --organise and --topic (throws naming --organise).
  FrameSourceOptions frameSource() const;
};

enum CommonOption : unsigned {
  kConfigDir = 1u << 0,
  kJson = 1u << 1,
  kFrameSource = 1u << 2,    // --organise and --topic: every command that reads frames
  kObject = 1u << 3,         // --object: the one object a simulated command places or grasps
  kCameraProfile = 1u << 4,  // --camera-profile: the noise model of the ROI stage run on those frames
  // The frame-source option set of a command that reads frames and runs the ROI stage on them.
  kRoiFrameSource = kFrameSource | kCameraProfile,
};

struct CommandInfo {
  std::string path;       // "segment", "bench segment", "trials merge"
  std::string summary;    // its line in --help
  unsigned common = 0;    // CommonOption bits
  std::string json_help;  // what --json prints; empty: "print the result as one JSON object"
};

// Declares the command's own options and callback; returns the object the
// common options are written into (it must live as long as the callback, e.g.
// a shared_ptr the callback holds), or nullptr when info.common is 0.
using CommandSetup = std::function<CommonOptions*(CLI::App& cmd)>;

struct CommandRegistration {
  CommandRegistration(CommandInfo info, CommandSetup setup = {});
};

// Every registered command on `app`, groups first, then by path. Throws
// vsgrasp::Error for a command under an unregistered group or registered twice.
void addRegisteredCommands(CLI::App& app);

// A command's result on stdout: `j` as indented JSON when o.json, else `text()`.
void printResult(const CommonOptions& o, const nlohmann::json& j, const std::function<void()>& text);
// JSON on stdout, the one way vsgrasp prints it: indented by 2, one newline after.
void printJson(const nlohmann::json& j);

// --method: vgg (visually guided) | nvgg (the arm controller only), and `both` for campaigns.
CLI::Option* addMethodOption(CLI::App& cmd, std::string& method, bool allow_both = false);
// --model-error MM, [0, 500]: the length of the random vector added to the camera-arm
// transform of the model (paper section VII); `help` says where it goes when not the default.
CLI::Option* addModelErrorOption(CLI::App& cmd, double& model_error_mm, const std::string& help = "");

// This program's path (/proc/self/exe), for commands that run it as child
// processes (trials). Throws vsgrasp::Error when it cannot be read.
std::string selfExecutable();

constexpr const char* kFaultsHelp =
    "fault injection SPEC through the driver interfaces, e.g. drop=0.3,freeze=0.01:1 (grasp/include/vsgrasp/grasp/"
    "fault_injection.h: drop, freeze, late, nan, nan_patch, pan_tilt_stall, arm_short, arm_late, camera_dies, "
    "arm_fails); none: no faults; default grasp.yaml's faults";

constexpr const char* kProfileHelp =
    "method profile: vsgrasp (ours, every extension) | paper (the paper's method as written) | a path to a profile "
    "YAML file (see configs/profiles/)";

}  // namespace vsgrasp::cli
