// The YAML comments of configs/ against the loaders: the range a loader checks
// is written once, in the loader (ConfigNode::number(key, min, max)), and the
// field's comment states it as "range [MIN, MAX]"; these tests fail when the two
// drift apart, when a comment states a range no loader checks, and when a field
// a loader reads has no comment at all.
//
// A field's comment is the one at the end of its value's line, else the comment
// lines directly above it, else (fields of list entries, documented once) a
// legend line "#   KEY ..." anywhere in its file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>

#include <unistd.h>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/dynamixel/dynamixel_pan_tilt.h"
#include "vsgrasp/grasp/grasp_config.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/perception/object_detector.h"
#if VSGRASP_WITH_SIM
#include "vsgrasp/experiments/sim_referee.h"
#include "vsgrasp/sim/sim_config.h"
#endif
#if VSGRASP_WITH_ROS
#include "vsgrasp/ros/ros_bridge.h"
#endif

using namespace vsgrasp;
namespace fs = std::filesystem;

namespace {

const std::string kConfigDir = VSGRASP_CONFIG_DIR;

// Every loader of configs/ on the files of `dir`: what they read, with their ranges.
std::vector<ConfigFieldRead> readEveryConfig(const std::string& dir) {
  ConfigReadRecorder recorder;
  loadCameraConfig(dir + "/camera.yaml");
  loadCameraProfiles(dir + "/camera_profiles.yaml");
  loadObjectCatalog(dir + "/objects.yaml");
  loadRobotModel(dir + "/robot.yaml");
  loadDetectorParams(dir + "/perception.yaml");
  loadPositionFilterParams(dir + "/perception.yaml");
  loadGripperTrackerParams(dir + "/perception.yaml");
  loadGraspConfig(dir + "/grasp.yaml");
  for (const std::string& p : namedConfigs(dir + "/profiles")) loadMethodProfile(p, dir);
  dynamixel::loadDynamixelPanTiltConfig(dir + "/pan_tilt_dynamixel.yaml");
#if VSGRASP_WITH_SIM
  for (const std::string& w : namedConfigs(dir + "/worlds")) {
    loadSimConfig(dir, w);   // the arm's error
    loadWorldJudge(dir, w);  // the referee's rules
  }
#endif
#if VSGRASP_WITH_ROS
  loadRosBridgeConfig(dir + "/ros.yaml");
#endif
  return recorder.fields();
}

std::vector<std::string> fileLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// The comment at the end of a YAML line ("" if none): from a '#' at the start or after a
// space, outside quotes.
std::string trailingComment(const std::string& line) {
  char quote = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
      return line.substr(i + 1);
    }
  }
  return "";
}

bool isCommentLine(const std::string& line) {
  const auto first = line.find_first_not_of(" \t");
  return first != std::string::npos && line[first] == '#';
}

// The last name of a field path: "roi.filter.min_px" -> "min_px", "objects[2].name" -> "name".
std::string lastKey(const std::string& path) {
  const auto dot = path.rfind('.');
  std::string key = dot == std::string::npos ? path : path.substr(dot + 1);
  return key.substr(0, key.find('['));
}

// A field's comment and the lines (1-based) it was taken from.
struct FieldComment {
  std::string text;
  std::vector<int> lines;
};

FieldComment fieldComment(const std::vector<std::string>& lines, int line, const std::string& key) {
  FieldComment c;
  if (line < 1 || line > int(lines.size())) return c;
  const std::string& value_line = lines[std::size_t(line - 1)];
  if (!isCommentLine(value_line)) {
    c.text = trailingComment(value_line);
    if (!c.text.empty()) return c.lines = {line}, c;
  }
  for (int i = line - 2; i >= 0 && isCommentLine(lines[std::size_t(i)]); --i) {
    c.text = trailingComment(lines[std::size_t(i)]) + " " + c.text;
    c.lines.push_back(i + 1);
  }
  if (!c.lines.empty()) return c;
  // A legend: "#   KEY  text" or "#   KEY, OTHER  text" (two spaces before the text).
  const std::regex legend("^#\\s+(?:\\w+, )*" + key + "(?:, \\w+)*\\s{2,}(.*)$");
  std::smatch m;
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (std::regex_match(lines[i], m, legend)) return {m[1], {int(i + 1)}};
  return c;
}

std::optional<ParamRange> statedRange(const std::string& comment) {
  static const std::regex range("range \\[\\s*([-+0-9.eE]+)\\s*,\\s*([-+0-9.eE]+)\\s*\\]");
  std::smatch m;
  if (!std::regex_search(comment, m, range)) return std::nullopt;
  return ParamRange{std::stod(m[1]), std::stod(m[2])};
}

// Whole numbers in full (2147483647), others to 6 significant digits (3.14159).
std::string bound(double v) {
  char b[32];
  if (std::abs(v) < 1e15 && v == std::floor(v))
    std::snprintf(b, sizeof b, "%.0f", v);
  else
    std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

bool sameBound(double stated, double checked) {
  return std::abs(stated - checked) <= 1e-5 * std::max(1.0, std::abs(checked));
}

std::string where(const ConfigFieldRead& f) {
  return fs::path(f.file).lexically_relative(kConfigDir).string() + ":" + std::to_string(f.line) + " " + f.path;
}

// Fields read as a whole section (a map or a list of maps): other paths start with theirs.
bool isSection(const ConfigFieldRead& f, const std::vector<ConfigFieldRead>& all) {
  return std::any_of(all.begin(), all.end(), [&](const ConfigFieldRead& g) {
    return g.file == f.file && g.path.size() > f.path.size() && g.path.compare(0, f.path.size(), f.path) == 0 &&
           (g.path[f.path.size()] == '.' || g.path[f.path.size()] == '[');
  });
}

// One line per disagreement between the loaders' reads and the comments of their files.
std::vector<std::string> commentProblems(const std::vector<ConfigFieldRead>& reads) {
  std::vector<std::string> problems;
  std::map<std::string, std::vector<std::string>> files;
  std::set<std::pair<std::string, int>> ranged_lines;  // comment lines of the fields read
  std::set<std::string> seen;
  for (const ConfigFieldRead& f : reads) {
    if (!seen.insert(f.file + "\n" + std::to_string(f.line) + "\n" + f.path).second) continue;  // read twice
    auto& lines = files.try_emplace(f.file, fileLines(f.file)).first->second;
    if (isSection(f, reads)) continue;
    const FieldComment comment = fieldComment(lines, f.line, lastKey(f.path));
    if (comment.text.find_first_not_of(" \t") == std::string::npos) {
      problems.push_back(where(f) + ": no comment (say what it means, its unit and range)");
      continue;
    }
    const auto stated = statedRange(comment.text);
    for (int l : comment.lines) ranged_lines.insert({f.file, l});  // reported here, if at all
    if (!f.ranged) {
      if (stated) problems.push_back(where(f) + ": the comment states a range the loader does not check");
      continue;
    }
    const std::string checked = "range [" + bound(f.range.min) + ", " + bound(f.range.max) + "]";
    if (!stated)
      problems.push_back(where(f) + ": the comment states no range; the loader checks " + checked);
    else if (!sameBound(stated->min, f.range.min) || !sameBound(stated->max, f.range.max))
      problems.push_back(where(f) + ": the comment states range [" + bound(stated->min) + ", " + bound(stated->max) +
                         "], the loader checks " + checked);
  }
  // A "range [..]" on a line no checked field is documented by: a stale range, or a field no loader reads.
  for (const auto& [file, lines] : files)
    for (std::size_t i = 0; i < lines.size(); ++i)
      if (statedRange(trailingComment(lines[i])) && !ranged_lines.count({file, int(i + 1)}))
        problems.push_back(fs::path(file).lexically_relative(kConfigDir).string() + ":" + std::to_string(i + 1) +
                           ": states a range that belongs to no field a loader checks");
  return problems;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

// A copy of configs/ in a temporary folder, `file` with `from` replaced by `to` (once, which must occur).
fs::path configCopyWith(const std::string& file, const std::string& from, const std::string& to) {
  const fs::path dir = fs::temp_directory_path() / ("vsgrasp_config_comments_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(kConfigDir, dir, fs::copy_options::recursive);
  std::ifstream in(dir / file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error(file + ": no '" + from + "'");
  text.replace(at, from.size(), to);
  std::ofstream(dir / file, std::ios::trunc) << text;
  return dir;
}

}  // namespace

TEST(ConfigComments, EveryFieldStatesTheRangeItsLoaderChecks) {
  const auto reads = readEveryConfig(kConfigDir);
  ASSERT_GT(reads.size(), 200u);  // every file was read
  const auto problems = commentProblems(reads);
  EXPECT_TRUE(problems.empty()) << problems.size() << " disagreements:\n" << joined(problems);
}

TEST(ConfigComments, ADriftedRangeIsFound) {
  const fs::path dir = configCopyWith("robot.yaml", "range [0.1, 3]", "range [0.1, 2]");
  const auto problems = commentProblems(readEveryConfig(dir.string()));
  fs::remove_all(dir);
  ASSERT_EQ(problems.size(), 1u) << joined(problems);
  EXPECT_NE(problems[0].find("arm.reach_m"), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("the loader checks range [0.1, 3]"), std::string::npos) << problems[0];
}

TEST(ConfigComments, ARangeNoLoaderChecksIsFound) {
  const fs::path dir = configCopyWith("robot.yaml", "# text", "# text, range [0, 1]");
  const auto problems = commentProblems(readEveryConfig(dir.string()));
  fs::remove_all(dir);
  ASSERT_EQ(problems.size(), 1u) << joined(problems);
  EXPECT_NE(problems[0].find("name: the comment states a range the loader does not check"), std::string::npos)
      << problems[0];
}

TEST(ConfigComments, AFieldWithoutCommentIsFound) {
  const fs::path dir = configCopyWith(
      "camera.yaml", "rate_hz: 30                     # Hz, range [0.1, 1000], frame rate", "rate_hz: 30");
  const auto problems = commentProblems(readEveryConfig(dir.string()));
  fs::remove_all(dir);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(joined(problems).find("rate_hz: no comment"), std::string::npos) << joined(problems);
}
