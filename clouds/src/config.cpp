#include "vsgrasp/clouds/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/module_loader.h"

namespace vsgrasp {

namespace {
std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

thread_local ConfigReadRecorder* read_recorder = nullptr;
}  // namespace

void requireInRange(const std::string& what, const std::string& name, double v, ParamRange r) {
  if (!r.contains(v))
    throw Error(what + ": parameter " + name + " must be in [" + fmt(r.min) + ", " + fmt(r.max) + "], got " + fmt(v));
}

ConfigReadRecorder::ConfigReadRecorder() : outer_(read_recorder) { read_recorder = this; }
ConfigReadRecorder::~ConfigReadRecorder() { read_recorder = outer_; }

void ConfigNode::recordRange(double min, double max) const {
  if (!read_recorder || read_recorder->fields().empty()) return;
  ConfigFieldRead& f = read_recorder->fields().back();
  f.ranged = true;
  f.range = {min, max};
}

struct ConfigNode::Override {
  YAML::Node value;
  std::string where;  // "OVERRIDE_FILE:LINE (overriding FILE)"
};

ConfigNode::ConfigNode(std::shared_ptr<const YAML::Node> node, std::string file, std::string prefix)
    : ConfigNode(std::move(node), std::move(file), std::move(prefix), nullptr) {}
ConfigNode::ConfigNode(std::shared_ptr<const YAML::Node> node, std::string file, std::string prefix,
                       std::shared_ptr<const Overrides> overrides)
    : node_(std::move(node)),
      file_(std::move(file)),
      prefix_(std::move(prefix)),
      used_(std::make_shared<std::set<std::string>>()),
      overrides_(std::move(overrides)) {}
ConfigNode::ConfigNode(const ConfigNode&) = default;
ConfigNode& ConfigNode::operator=(const ConfigNode&) = default;
ConfigNode::~ConfigNode() = default;

ConfigNode ConfigNode::loadFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path + ": no such configuration file");
  try {
    auto node = std::make_shared<YAML::Node>(YAML::LoadFile(path));
    if (!node->IsMap()) throw Error(path + ": top level must be a map of fields");
    return ConfigNode(node, path, "");
  } catch (const YAML::Exception& e) {
    throw Error(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
}

ConfigNode ConfigNode::parse(const std::string& text, const std::string& name) {
  try {
    auto node = std::make_shared<YAML::Node>(YAML::Load(text));
    if (!node->IsMap()) throw Error(name + ": top level must be a map of fields");
    return ConfigNode(node, name, "");
  } catch (const YAML::Exception& e) {
    throw Error(name + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
}

std::string ConfigNode::path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

const ConfigNode::Override* ConfigNode::overridden(const std::string& key) const {
  if (!overrides_) return nullptr;
  const auto o = overrides_->find(path(key));
  return o == overrides_->end() ? nullptr : &o->second;
}

std::string ConfigNode::where(const std::string& key) const {
  if (const Override* o = overridden(key)) return o->where;
  std::string w = file_;
  YAML::Node n = (*node_)[key];
  const YAML::Mark mark = (n.IsDefined() ? n.Mark() : node_->Mark());
  if (mark.line >= 0) w += ":" + std::to_string(mark.line + 1);
  return w;
}

void ConfigNode::fail(const std::string& key, const std::string& problem) const {
  throw Error(where(key) + ": field '" + path(key) + "': " + problem);
}

std::vector<std::string> ConfigNode::keys() const {
  std::vector<std::string> out;
  if (!node_->IsMap()) return out;
  for (auto it = node_->begin(); it != node_->end(); ++it)
    if (it->first.IsScalar()) out.push_back(it->first.Scalar());
  return out;
}

ConfigNode ConfigNode::withOverrides(const ConfigNode& overrides) const {
  auto map = std::make_shared<Overrides>(overrides_ ? *overrides_ : Overrides{});
  for (const std::string& key : overrides.keys()) {
    const YAML::Node value = overrides.get(key);
    if (value.IsMap()) overrides.fail(key, "must be a value, not a map (name the field with a dotted path)");
    YAML::Node at(*node_);  // a handle on this file's tree, only read
    for (std::size_t a = 0, b; a <= key.size(); a = b + 1) {
      b = std::min(key.find('.', a), key.size());
      const std::string part = key.substr(a, b - a);
      const YAML::Node parent = at;  // const access: no key is ever added
      if (!parent.IsMap() || part.empty() || !parent[part].IsDefined())
        overrides.fail(key, "names no field of " + file_);
      at.reset(parent[part]);
    }
    if (at.IsMap()) overrides.fail(key, "is a section of " + file_ + ", not a field");
    const YAML::Mark mark = value.Mark();
    (*map)[path(key)] = {value, overrides.file() + (mark.line >= 0 ? ":" + std::to_string(mark.line + 1) : "") +
                                    " (overriding " + file_ + ")"};
  }
  return ConfigNode(node_, file_, prefix_, map);
}

bool ConfigNode::has(const std::string& key) const {
  if (overridden(key)) return true;
  return node_->IsMap() && (*node_)[key].IsDefined() && !(*node_)[key].IsNull();
}

YAML::Node ConfigNode::get(const std::string& key) const {
  used_->insert(key);
  if (const Override* o = overridden(key)) return o->value;
  YAML::Node n = (*node_)[key];
  if (!n.IsDefined() || n.IsNull()) fail(key, "is missing");
  if (read_recorder) read_recorder->fields().push_back({file_, n.Mark().line + 1, path(key), false, {}});
  return n;
}

void ConfigNode::allow(const std::string& key) const { used_->insert(key); }

double ConfigNode::number(const std::string& key, double min, double max) const {
  YAML::Node n = get(key);
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v))
    fail(key, "must be a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("a list or map")) + "'");
  if (!std::isfinite(v)) fail(key, "must be finite");
  recordRange(min, max);
  if (v < min || v > max) fail(key, "must be in [" + fmt(min) + ", " + fmt(max) + "], got " + fmt(v));
  return v;
}

int ConfigNode::integer(const std::string& key, int min, int max) const {
  YAML::Node n = get(key);
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v))
    fail(key, "must be an integer, got '" + (n.IsScalar() ? n.Scalar() : std::string("a list or map")) + "'");
  recordRange(min, max);
  if (v < min || v > max)
    fail(key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + std::to_string(v));
  return int(v);
}

bool ConfigNode::flag(const std::string& key) const {
  YAML::Node n = get(key);
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail(key, "must be true or false");
  return v;
}

std::string ConfigNode::text(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsScalar()) fail(key, "must be a string");
  return n.Scalar();
}

std::string ConfigNode::choice(const std::string& key, const std::vector<std::string>& allowed) const {
  const std::string v = text(key);
  for (const auto& a : allowed)
    if (a == v) return v;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  fail(key, "must be one of {" + list + "}, got '" + v + "'");
}

std::vector<double> ConfigNode::numbers(const std::string& key, std::size_t count_min, std::size_t count_max,
                                        double min, double max) const {
  YAML::Node n = get(key);
  if (!n.IsSequence()) fail(key, "must be a list of numbers");
  recordRange(min, max);
  if (n.size() < count_min || n.size() > count_max)
    fail(key, "must have " +
                  (count_min == count_max ? std::to_string(count_min)
                                          : std::to_string(count_min) + " to " + std::to_string(count_max)) +
                  " entries, got " + std::to_string(n.size()));
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0.0;
    if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v) || !std::isfinite(v))
      fail(key, "entry " + std::to_string(i) + " is not a finite number");
    if (v < min || v > max)
      fail(key, "entry " + std::to_string(i) + " must be in [" + fmt(min) + ", " + fmt(max) + "], got " + fmt(v));
    out.push_back(v);
  }
  return out;
}

ConfigNode ConfigNode::child(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsMap()) fail(key, "must be a map of fields");
  return ConfigNode(std::make_shared<YAML::Node>(n), file_, path(key), overrides_);
}

std::vector<ConfigNode> ConfigNode::list(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsSequence()) fail(key, "must be a list");
  std::vector<ConfigNode> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsMap()) fail(key, "entry " + std::to_string(i) + " must be a map of fields");
    out.push_back(
        ConfigNode(std::make_shared<YAML::Node>(n[i]), file_, path(key) + "[" + std::to_string(i) + "]", overrides_));
  }
  return out;
}

void ConfigNode::rejectUnknownKeys() const {
  if (!node_->IsMap()) return;
  for (auto it = node_->begin(); it != node_->end(); ++it) {
    // A key may be a list, a map or null ("? [a, b]: 1"): as<std::string>() throws YAML::BadConversion.
    if (!it->first.IsScalar()) {
      const YAML::Mark mark = it->first.Mark();
      throw Error(file_ + (mark.line >= 0 ? ":" + std::to_string(mark.line + 1) : std::string()) + ": " +
                  (prefix_.empty() ? std::string("a key") : "a key of '" + prefix_ + "'") +
                  " is not a name (a list, a map or empty)");
    }
    const std::string key = it->first.Scalar();
    if (!used_->count(key)) fail(key, "is not a known field (misspelt?)");
  }
}

std::vector<std::string> namedConfigs(const std::string& folder) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(folder, ec))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string namedConfigFile(const std::string& folder, const std::string& name, const std::string& what) {
  namespace fs = std::filesystem;
  if (name.empty()) throw Error(what + ": empty name (give a name in " + folder + " or a path to a YAML file)");
  const auto ends = [&](const std::string& e) {
    return name.size() >= e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0;
  };
  std::error_code ec;
  if (name.find('/') != std::string::npos || ends(".yaml") || ends(".yml")) {
    if (!fs::is_regular_file(name, ec))
      throw Error(what + " file '" + name + "': not found (it does not exist or is not a file)");
    return name;
  }
  const fs::path file = fs::path(folder) / (name + ".yaml");
  if (fs::is_regular_file(file, ec)) return file.string();
  std::string known;
  for (const auto& n : namedConfigs(folder)) known += (known.empty() ? "" : ", ") + n;
  throw Error("unknown " + what + " '" + name + "' (known: " + (known.empty() ? "none in " + folder : known) +
              "; or give the path to a " + what + " YAML file)");
}

std::string defaultConfigDir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const char* env = std::getenv("VSGRASP_CONFIG_DIR"); env && *env) {
    if (!fs::is_directory(env, ec)) throw Error(std::string("VSGRASP_CONFIG_DIR=") + env + ": not a folder");
    return env;
  }
  // Relative to the running executable: share/vsgrasp/configs of an install
  // prefix; the build tree mirrors it with a link to the source configs/
  // (written at configure time), so one rule serves both and no path is
  // compiled in. VSGRASP_BIN_TO_CONFIG_DIR comes from GNUInstallDirs.
  const fs::path dir = (executableDir() / VSGRASP_BIN_TO_CONFIG_DIR).lexically_normal();
  if (fs::is_directory(dir, ec)) return dir.string();
  throw Error("no configs folder: VSGRASP_CONFIG_DIR is not set and " + dir.string() +
              " does not exist (set VSGRASP_CONFIG_DIR or pass --config-dir)");
}

}  // namespace vsgrasp
