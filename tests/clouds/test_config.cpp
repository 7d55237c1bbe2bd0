#include <fstream>

#include "../test_util.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {

std::string readAll(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The shipped file with one line's value replaced, written to a temp file.
std::string mutated(const TempDir& dir, const std::string& file, const std::string& from, const std::string& to) {
  std::string text = readAll(kConfigs + "/" + file);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const std::string out = dir / file;
  std::ofstream(out) << text;
  return out;
}
}  // namespace

TEST(Config, ShippedFilesLoad) {
  const CameraConfig cam = loadCameraConfig(kConfigs + "/camera.yaml");
  EXPECT_EQ(cam.intrinsics.width, 640);
  EXPECT_GT(cam.intrinsics.fx, 500);
  EXPECT_DOUBLE_EQ(cam.rate_hz, 30.0);
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  EXPECT_GE(objects.objects.size(), 5u);
  EXPECT_GT(objects.find("water_bottle").diameter_m, 0.03);
  const RobotModel robot = loadRobotModel(kConfigs + "/robot.yaml");
  EXPECT_EQ(robot.arm_dof, 7);
  EXPECT_NEAR(robot.arm_position_error_m, 0.03, 1e-9);
}

TEST(Config, EveryShippedNumberHasAUnitComment) {
  // Lines with a number value and no comment are undocumented parameters.
  for (const char* f : {"camera.yaml", "objects.yaml", "robot.yaml"}) {
    std::ifstream in(kConfigs + "/" + f);
    std::string line;
    int n = 0;
    bool in_list = false;
    while (std::getline(in, line)) {
      ++n;
      if (line.rfind("objects:", 0) == 0) in_list = true;  // list entries are documented in the header
      const auto colon = line.find(':');
      if (in_list || colon == std::string::npos || line.find_first_not_of(' ') == line.find('#')) continue;
      const std::string value = line.substr(colon + 1, line.find('#') - colon - 1);
      if (value.find_first_of("0123456789") == std::string::npos) continue;
      EXPECT_NE(line.find('#'), std::string::npos) << f << ":" << n << " has no comment: " << line;
    }
  }
}

TEST(Config, MissingFieldNamesFileAndField) {
  TempDir dir;
  const std::string p = mutated(dir, "camera.yaml", "  fy_px: 570.3", "  # fy removed");
  EXPECT_ERROR_MENTIONS(loadCameraConfig(p), p, "intrinsics.fy_px", "missing");
}

TEST(Config, OutOfRangeNamesFieldRangeAndValue) {
  TempDir dir;
  const std::string p = mutated(dir, "robot.yaml", "position_error_m: 0.030", "position_error_m: 3.0");
  EXPECT_ERROR_MENTIONS(loadRobotModel(p), p, "arm.position_error_m", "[0, 0.2]", "3");
}

TEST(Config, WrongTypeIsAnError) {
  TempDir dir;
  const std::string p = mutated(dir, "camera.yaml", "rate_hz: 30", "rate_hz: fast");
  EXPECT_ERROR_MENTIONS(loadCameraConfig(p), "rate_hz", "number", "fast");
}

TEST(Config, UnknownKeyIsRejected) {
  TempDir dir;
  const std::string p = mutated(dir, "camera.yaml", "rate_hz: 30", "rate_hz: 30\nrate_hzz: 31");
  EXPECT_ERROR_MENTIONS(loadCameraConfig(p), "rate_hzz", "not a known field");
}

TEST(Config, CrossFieldChecks) {
  TempDir dir;
  const std::string p = mutated(dir, "camera.yaml", "max_range_m: 3.5", "max_range_m: 0.4");
  EXPECT_ERROR_MENTIONS(loadCameraConfig(p), "max_range_m", "greater than min_range_m");
}

TEST(Config, ErrorsCarryTheLineNumber) {
  const auto root = ConfigNode::parse("a: 1\nb: 2\nc: -7\n", "inline.yaml");
  EXPECT_ERROR_MENTIONS(root.number("c", 0, 1), "inline.yaml:3", "field 'c'");
}

TEST(Config, UnknownObjectListsKnownNames) {
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  EXPECT_ERROR_MENTIONS(objects.find("teapot"), "teapot", "water_bottle", "soda_can");
}

TEST(Config, TheDefaultObjectIsOneConfigField) {
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  EXPECT_EQ(objects.defaultObject().name, "water_bottle");
  EXPECT_EQ(defaultObjectName(kConfigs), "water_bottle");
  EXPECT_EQ(objects.nameOr(""), "water_bottle");
  EXPECT_EQ(objects.nameOr("mug"), "mug");
  TempDir dir;
  const std::string p = mutated(dir, "objects.yaml", "default_object: water_bottle", "default_object: teapot");
  EXPECT_ERROR_MENTIONS(loadObjectCatalog(p), p, "default_object", "teapot", "not one of the objects", "mug");
  EXPECT_ERROR_MENTIONS(ObjectCatalog().defaultObject(), "no default_object");
}

TEST(Config, DuplicateObjectIsRejected) {
  const auto root = ConfigNode::parse(
      "objects:\n  - {name: a, diameter_m: 0.05, height_m: 0.1, mass_kg: 0.1, colour: red}\n"
      "  - {name: a, diameter_m: 0.06, height_m: 0.1, mass_kg: 0.1, colour: blue}\n",
      "dup.yaml");
  EXPECT_ERROR_MENTIONS(parseObjectCatalog(root), "dup.yaml", "objects[1].name", "duplicate");
}

TEST(Config, MissingFileIsAnError) {
  EXPECT_ERROR_MENTIONS(loadCameraConfig("/nonexistent/camera.yaml"), "/nonexistent/camera.yaml");
}

// Found by fuzzing (issue 18, tests/fuzz/regressions/yaml/): a complex key ("? ...")
// made rejectUnknownKeys() throw YAML::BadConversion, an internal error (exit 3).
TEST(Config, KeysThatAreNotNamesAreNamedErrors) {
  for (const char* text : {"a: 1\n? [x, y]\n: 2\n", "a: 1\n? {k: v}\n: 2\n", "a: 1\n?\n: 2\n"}) {
    const ConfigNode n = ConfigNode::parse(text, "keys.yaml");
    EXPECT_EQ(n.integer("a", 0, 9), 1);
    EXPECT_ERROR_MENTIONS(n.rejectUnknownKeys(), "keys.yaml", "is not a name");
  }
  const ConfigNode sub = ConfigNode::parse("s:\n  ? [1]\n  : 2\n", "sub.yaml");
  EXPECT_ERROR_MENTIONS(sub.child("s").rejectUnknownKeys(), "sub.yaml:2", "a key of 's'", "is not a name");
}

// A method profile's overrides of another file's fields (ConfigNode::withOverrides).
TEST(Config, OverridesReplaceFieldsAndTheirErrorsNameBothFiles) {
  const auto base = ConfigNode::parse("a:\n  b: 1\n  c: {d: 2}\ne: x\n", "base.yaml");
  const auto over = ConfigNode::parse("perception:\n  a.b: 5\n  a.c.d: 3\n", "profile.yaml").child("perception");
  const ConfigNode merged = base.withOverrides(over);
  EXPECT_EQ(merged.child("a").number("b", 0, 10), 5);
  EXPECT_EQ(merged.child("a").child("c").number("d", 0, 10), 3);
  EXPECT_EQ(merged.text("e"), "x") << "untouched fields stay";
  EXPECT_EQ(base.child("a").number("b", 0, 10), 1) << "the base is not changed";
  EXPECT_EQ(merged.file(), "base.yaml");
  // A replaced value out of range: the error points at the profile's line and names the base file.
  EXPECT_ERROR_MENTIONS(merged.child("a").number("b", 0, 2), "profile.yaml:2", "overriding base.yaml", "field 'a.b'");
  EXPECT_ERROR_MENTIONS(merged.child("a").number("b", 0, 2), "must be in [0, 2], got 5");
  // A field it does not replace keeps its own file and line.
  EXPECT_ERROR_MENTIONS(merged.child("a").child("c").number("d", 5, 6), "profile.yaml:3");
  EXPECT_ERROR_MENTIONS(base.child("a").number("b", 5, 6), "base.yaml:2");
  // Paths that name no field, a section, or a map value: named in the profile.
  for (const char* bad :
       {"p:\n  a.x: 1\n", "p:\n  a..b: 1\n", "p:\n  e.f: 1\n", "p:\n  a.c: 1\n", "p:\n  a.b: {z: 1}\n"}) {
    const auto o = ConfigNode::parse(bad, "profile.yaml").child("p");
    EXPECT_ERROR_MENTIONS(base.withOverrides(o), "profile.yaml", "field 'p.");
  }
}
