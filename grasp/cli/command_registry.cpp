#include "command_registry.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include "frame_options.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp::cli {

namespace {

struct Registered {
  CommandInfo info;
  CommandSetup setup;
};

// A function-local static: registrations run during static initialisation, in
// any order across files.
std::vector<Registered>& registry() {
  static std::vector<Registered> r;
  return r;
}

// The group everything under "bench" belongs to; the others are their commands' files'.
const CommandRegistration kBenchGroup{{"bench", "Benchmarks: figures and ratios measured in one run"}};

std::vector<std::string> registryWords(const std::string& path) {
  std::vector<std::string> w;
  std::istringstream in(path);
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

void declareCommonOptions(CLI::App& cmd, const CommandInfo& info, CommonOptions& o) {
  if (info.common & kConfigDir) {
    o.config_dir = defaultConfigDir();  // throws naming the places searched when there is none
    cmd.add_option("--config-dir", o.config_dir, "folder of the YAML configs")->capture_default_str();
  }
  if (info.common & kJson)
    cmd.add_flag("--json", o.json, info.json_help.empty() ? "print the result as one JSON object" : info.json_help);
  if (info.common & kObject) {
    cmd.add_option("--object", o.object, "object (configs/objects.yaml); default: its default_object");
    // After this command's options are parsed, before it runs: the default from the configs it was given.
    cmd.parse_complete_callback([&o] {
      if (o.object.empty()) o.object = defaultObjectName(o.config_dir.empty() ? defaultConfigDir() : o.config_dir);
    });
  }
  if (info.common & kFrameSource) {
    addOrganiseOption(&cmd, o.organise);
    addTopicOption(&cmd, o.topic);
  }
  if (info.common & kCameraProfile) addCameraProfileOption(&cmd, o.camera_profile);
}

}  // namespace

FrameSourceOptions CommonOptions::frameSource() const { return frameSourceOptions(organise, topic); }

CommandRegistration::CommandRegistration(CommandInfo info, CommandSetup setup) {
  registry().push_back({std::move(info), std::move(setup)});
}

void addRegisteredCommands(CLI::App& app) {
  std::vector<const Registered*> order;
  for (const Registered& r : registry()) order.push_back(&r);
  // Shorter paths first (a group before its commands), then by name.
  std::sort(order.begin(), order.end(), [](const Registered* a, const Registered* b) {
    const auto wa = registryWords(a->info.path), wb = registryWords(b->info.path);
    return wa.size() != wb.size() ? wa.size() < wb.size() : a->info.path < b->info.path;
  });
  std::map<std::string, CLI::App*> made;
  for (const Registered* r : order) {
    const std::vector<std::string> w = registryWords(r->info.path);
    if (w.empty()) throw Error("command registry: a command without a name");
    if (made.count(r->info.path)) throw Error("command registry: '" + r->info.path + "' is registered twice");
    std::string parent_path;
    for (std::size_t i = 0; i + 1 < w.size(); ++i) parent_path += (i ? " " : "") + w[i];
    CLI::App* parent = &app;
    if (!parent_path.empty()) {
      const auto p = made.find(parent_path);
      if (p == made.end())
        throw Error("command registry: '" + r->info.path + "' is under '" + parent_path + "', which nobody registers");
      parent = p->second;
    }
    CLI::App* cmd = parent->add_subcommand(w.back(), r->info.summary);
    made[r->info.path] = cmd;
    if (!r->setup) {  // a group: one of its commands must be given
      cmd->require_subcommand(1);
      continue;
    }
    CommonOptions* common = r->setup(*cmd);
    if (r->info.common != 0) {
      if (!common) throw Error("command registry: '" + r->info.path + "' asks for common options but gives no object");
      declareCommonOptions(*cmd, r->info, *common);
    }
  }
}

void printJson(const nlohmann::json& j) { std::cout << j.dump(2) << "\n" << std::flush; }

void printResult(const CommonOptions& o, const nlohmann::json& j, const std::function<void()>& text) {
  if (o.json)
    printJson(j);
  else if (text)
    text();
}

CLI::Option* addMethodOption(CLI::App& cmd, std::string& method, bool allow_both) {
  if (allow_both)
    return cmd.add_option("--method", method, "nvgg, vgg or both")
        ->check(CLI::IsMember({"nvgg", "vgg", "both"}))
        ->capture_default_str();
  return cmd.add_option("--method", method, "vgg (visually guided) or nvgg (arm controller only)")
      ->check(CLI::IsMember({"vgg", "nvgg"}))
      ->capture_default_str();
}

CLI::Option* addModelErrorOption(CLI::App& cmd, double& model_error_mm, const std::string& help) {
  return cmd
      .add_option("--model-error", model_error_mm,
                  help.empty() ? "mm, random vector added to the camera-arm transform of the model" : help)
      ->check(CLI::Range(0.0, 500.0))
      ->capture_default_str();
}

std::string selfExecutable() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find this executable (/proc/self/exe): " + ec.message());
  return p.string();
}

}  // namespace vsgrasp::cli
