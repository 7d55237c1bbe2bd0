#pragma once
// Validating YAML configuration reader.
//
// Every field is required (the YAML files in configs/ are the single place
// where defaults are written, each with its unit), checked for type and range,
// and unknown keys are rejected so a typo never falls back to a silent default.
// Errors read "FILE:LINE: field 'a.b.c': PROBLEM".
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "vsgrasp/clouds/param_range.h"

namespace YAML {
class Node;
}

namespace vsgrasp {

// A field a ConfigNode read: `path` of `file`, its value on `line` (1-based) and,
// when it is a number (or list of numbers) checked by range, that range.
struct ConfigFieldRead {
  std::string file;
  int line = 0;
  std::string path;
  bool ranged = false;
  ParamRange range;
};
// While one is alive, every field a ConfigNode reads on this thread is recorded in
// it: the YAML comments are tested against these (tests/configs/test_config_comments.cpp).
class ConfigReadRecorder {
 public:
  ConfigReadRecorder();
  ~ConfigReadRecorder();
  ConfigReadRecorder(const ConfigReadRecorder&) = delete;
  ConfigReadRecorder& operator=(const ConfigReadRecorder&) = delete;
  const std::vector<ConfigFieldRead>& fields() const { return fields_; }
  std::vector<ConfigFieldRead>& fields() { return fields_; }

 private:
  std::vector<ConfigFieldRead> fields_;
  ConfigReadRecorder* outer_;
};

class ConfigNode {
 public:
  // Loads a YAML file; throws vsgrasp::Error naming the file on I/O or syntax errors.
  static ConfigNode loadFile(const std::string& path);
  // Parses YAML text (for tests and embedded defaults); `name` stands in for the file.
  static ConfigNode parse(const std::string& text, const std::string& name);

  double number(const std::string& key, double min, double max) const;
  double number(const std::string& key, ParamRange r) const { return number(key, r.min, r.max); }
  int integer(const std::string& key, int min, int max) const;
  int integer(const std::string& key, ParamRange r) const { return integer(key, int(r.min), int(r.max)); }
  bool flag(const std::string& key) const;
  std::string text(const std::string& key) const;
  // One of `allowed`.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed) const;
  std::vector<double> numbers(const std::string& key, std::size_t count_min, std::size_t count_max, double min,
                              double max) const;
  ConfigNode child(const std::string& key) const;
  std::vector<ConfigNode> list(const std::string& key) const;  // a sequence of maps
  bool has(const std::string& key) const;

  // This config (loaded from a file) with some of its fields replaced: `overrides` is
  // a map of dotted field paths of this file ("roi.part_merge.enabled") to values,
  // e.g. a method profile's `perception` section. Each path must name an existing
  // field of this file whose value is not a map; otherwise overrides.fail() names the
  // key. An error about a replaced field later names the override's file and line,
  // and this file.
  ConfigNode withOverrides(const ConfigNode& overrides) const;
  // The keys of this map, in file order.
  std::vector<std::string> keys() const;

  // Throws for keys of this map that were never read (catches typos).
  void rejectUnknownKeys() const;
  // Marks a key as known without reading it (optional foreign fields).
  void allow(const std::string& key) const;

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
  const std::string& file() const { return file_; }
  std::string path(const std::string& key) const;

  ConfigNode(const ConfigNode&);
  ConfigNode& operator=(const ConfigNode&);
  ~ConfigNode();

 private:
  ConfigNode(std::shared_ptr<const YAML::Node> node, std::string file, std::string prefix);
  struct Override;  // a replaced field's value and where it was written
  using Overrides = std::map<std::string, Override>;
  ConfigNode(std::shared_ptr<const YAML::Node> node, std::string file, std::string prefix,
             std::shared_ptr<const Overrides> overrides);
  std::string where(const std::string& key) const;  // "FILE:LINE" of key's value (its override's, if any)
  const Override* overridden(const std::string& key) const;
  YAML::Node get(const std::string& key) const;
  void recordRange(double min, double max) const;  // the range of the field get() just read

  std::shared_ptr<const YAML::Node> node_;
  std::string file_;
  std::string prefix_;
  std::shared_ptr<std::set<std::string>> used_;
  // Dotted paths replaced by withOverrides (read in place of this file's values).
  std::shared_ptr<const Overrides> overrides_;
};

// Configs chosen by name (worlds, method profiles): `folder`/NAME.yaml, or a path
// to such a file (given with a '/' or ending in .yaml or .yml).
// The names in `folder` (its *.yaml, sorted).
std::vector<std::string> namedConfigs(const std::string& folder);
// The file `name_or_path` stands for. Throws vsgrasp::Error: "unknown WHAT 'NAME'
// (known: a, b; or give the path to a WHAT YAML file)" or "WHAT file 'PATH': not found (...)".
std::string namedConfigFile(const std::string& folder, const std::string& name_or_path, const std::string& what);

// configs/: $VSGRASP_CONFIG_DIR, else <exe dir>/../share/vsgrasp/configs (install or build tree); throws naming both.
std::string defaultConfigDir();

}  // namespace vsgrasp
