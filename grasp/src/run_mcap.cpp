// run.mcap (run_mcap.h): a run in Foxglove's well-known schemas, JSON encoded.
#include "vsgrasp/grasp/run_mcap.h"

#include <nlohmann/json.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/rosbag2/mcap.h"
#include "vsgrasp/version.h"

namespace vsgrasp {

namespace {

using nlohmann::json;

constexpr const char* kBaseFrame = "base";

// ---- Foxglove's JSON conventions: times as {sec, nsec}, bytes as base64 ------

std::uint64_t nanoseconds(double t_s) {
  return std::isfinite(t_s) && t_s > 0 ? std::uint64_t(std::llround(t_s * 1e9)) : 0;
}
json timeJson(std::uint64_t ns) { return {{"sec", ns / 1000000000u}, {"nsec", ns % 1000000000u}}; }
json vector3(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
json quaternion(const Eigen::Quaterniond& q) { return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}; }
json poseJson(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  const bool turn = q.coeffs().allFinite() && q.norm() > 0;  // none from a degenerate axis
  return {{"position", vector3(p)},
          {"orientation", quaternion(turn ? q.normalized() : Eigen::Quaterniond::Identity())}};
}
json colour(double r, double g, double b, double a) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* const k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const std::size_t n = bytes.size();
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t v = std::uint32_t(bytes[i]) << 16 | (i + 1 < n ? std::uint32_t(bytes[i + 1]) << 8 : 0) |
                            (i + 2 < n ? std::uint32_t(bytes[i + 2]) : 0);
    out += k[v >> 18 & 63];
    out += k[v >> 12 & 63];
    out += i + 1 < n ? k[v >> 6 & 63] : '=';
    out += i + 2 < n ? k[v & 63] : '=';
  }
  return out;
}

// ---- the schemas: Foxglove's definitions (foxglove-sdk schemas/jsonschema),
// the fields this file writes, each of them required ---------------------------

json typed(const char* type) { return {{"type", type}}; }
json arrayOf(json items) { return {{"type", "array"}, {"items", std::move(items)}}; }
json object(const char* title, json properties) {
  json required = json::array();
  for (const auto& [key, value] : properties.items()) required.push_back(key);
  return {{"title", title}, {"type", "object"}, {"properties", std::move(properties)}, {"required", required}};
}
json enumeration(const char* title, const std::vector<const char*>& names) {
  json one_of = json::array();
  for (std::size_t i = 0; i < names.size(); ++i) one_of.push_back({{"title", names[i]}, {"const", i}});
  return {{"title", title}, {"oneOf", one_of}};
}
json timeSchema(const char* title) {  // "time" (sec >= 0) or "duration"
  json sec = typed("integer");
  if (std::string(title) == "time") sec["minimum"] = 0;
  return object(title, {{"sec", sec}, {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}});
}
json vector3Schema() {
  return object("foxglove.Vector3", {{"x", typed("number")}, {"y", typed("number")}, {"z", typed("number")}});
}
json poseSchema() {
  const json q =
      object("foxglove.Quaternion",
             {{"x", typed("number")}, {"y", typed("number")}, {"z", typed("number")}, {"w", typed("number")}});
  return object("foxglove.Pose", {{"position", vector3Schema()}, {"orientation", q}});
}
json colourSchema() {
  return object("foxglove.Color",
                {{"r", typed("number")}, {"g", typed("number")}, {"b", typed("number")}, {"a", typed("number")}});
}

json frameTransformSchema() {
  const json q = poseSchema()["properties"]["orientation"];
  return object("foxglove.FrameTransform", {{"timestamp", timeSchema("time")},
                                            {"parent_frame_id", typed("string")},
                                            {"child_frame_id", typed("string")},
                                            {"translation", vector3Schema()},
                                            {"rotation", q}});
}

json logSchema() {
  return object("foxglove.Log",
                {{"timestamp", timeSchema("time")},
                 {"level", enumeration("foxglove.LogLevel", {"UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"})},
                 {"message", typed("string")},
                 {"name", typed("string")},
                 {"file", typed("string")},
                 {"line", {{"type", "integer"}, {"minimum", 0}}}});
}

json pointCloudSchema() {
  const json numeric = enumeration(
      "foxglove.NumericType", {"UNKNOWN", "UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32", "FLOAT32", "FLOAT64"});
  const json field =
      object("foxglove.PackedElementField",
             {{"name", typed("string")}, {"offset", {{"type", "integer"}, {"minimum", 0}}}, {"type", numeric}});
  return object("foxglove.PointCloud", {{"timestamp", timeSchema("time")},
                                        {"frame_id", typed("string")},
                                        {"pose", poseSchema()},
                                        {"point_stride", {{"type", "integer"}, {"minimum", 0}}},
                                        {"fields", arrayOf(field)},
                                        {"data", {{"type", "string"}, {"contentEncoding", "base64"}}}});
}

// A primitive list run.mcap leaves empty: its items as Foxglove defines them, not repeated here.
json unused(const std::string& primitive) { return arrayOf({{"title", "foxglove." + primitive}, {"type", "object"}}); }

json sceneUpdateSchema() {
  const json shape = {{"pose", poseSchema()}, {"size", vector3Schema()}, {"color", colourSchema()}};  // cube, sphere
  json cylinder = shape;
  cylinder["bottom_scale"] = typed("number"), cylinder["top_scale"] = typed("number");
  json entity = {
      {"timestamp", timeSchema("time")},
      {"frame_id", typed("string")},
      {"id", typed("string")},
      {"lifetime", timeSchema("duration")},
      {"frame_locked", typed("boolean")},
      {"metadata", arrayOf(object("foxglove.KeyValuePair", {{"key", typed("string")}, {"value", typed("string")}}))},
      {"cubes", arrayOf(object("foxglove.CubePrimitive", shape))},
      {"spheres", arrayOf(object("foxglove.SpherePrimitive", shape))},
      {"cylinders", arrayOf(object("foxglove.CylinderPrimitive", cylinder))}};
  for (const auto& [list, primitive] :
       std::vector<std::pair<const char*, const char*>>{{"arrows", "ArrowPrimitive"},
                                                        {"lines", "LinePrimitive"},
                                                        {"triangles", "TriangleListPrimitive"},
                                                        {"texts", "TextPrimitive"},
                                                        {"models", "ModelPrimitive"}})
    entity[list] = unused(primitive);
  const json deletion = object("foxglove.SceneEntityDeletion",
                               {{"timestamp", timeSchema("time")},
                                {"type", enumeration("foxglove.SceneEntityDeletionType", {"MATCHING_ID", "ALL"})},
                                {"id", typed("string")}});
  return object("foxglove.SceneUpdate", {{"deletions", arrayOf(deletion)},
                                         {"entities", arrayOf(object("foxglove.SceneEntity", std::move(entity)))}});
}

struct Channels {
  std::uint16_t tf = 0, scene = 0, points = 0, log = 0;
};

Channels addChannels(mcap::McapWriter& w) {
  auto add = [&w](const char* schema_name, const json& schema, const char* topic) {
    return w.addChannel(w.addSchema(schema_name, "jsonschema", schema.dump()), topic, "json");
  };
  Channels c;
  c.tf = add("foxglove.FrameTransform", frameTransformSchema(), "/tf");
  c.scene = add("foxglove.SceneUpdate", sceneUpdateSchema(), "/scene");
  c.points = add("foxglove.PointCloud", pointCloudSchema(), "/camera/points");
  c.log = add("foxglove.Log", logSchema(), "/log");
  return c;
}

// ---- the messages -----------------------------------------------------------

struct Message {
  std::uint16_t channel = 0;
  std::uint64_t time_ns = 0;
  std::string data;
};
using Messages = std::vector<Message>;

void add(Messages& out, std::uint16_t channel, std::uint64_t t, const json& message) {
  out.push_back({channel, t, message.dump()});
}

json transform(std::uint64_t t, const std::string& child, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return {{"timestamp", timeJson(t)},
          {"parent_frame_id", kBaseFrame},
          {"child_frame_id", child},
          {"translation", vector3(p)},
          {"rotation", quaternion(q.normalized())}};
}

// How long what is drawn at `t` lives: until the next of `times` (sorted) after
// it, a tenth longer so that it does not blink out before it is replaced; the
// last lives on (Foxglove's lifetime 0).
json lifetimeUntilNext(const std::vector<double>& times, double t) {
  if (!std::isfinite(t)) return timeJson(0);
  const auto next = std::upper_bound(times.begin(), times.end(), t);
  if (next == times.end()) return timeJson(0);
  return timeJson(std::max<std::uint64_t>(1, nanoseconds(1.1 * (*next - t))));
}

json entity(const std::string& id, std::uint64_t t, const json& lifetime, const char* kind, json primitive) {
  json e = {{"timestamp", timeJson(t)}, {"frame_id", kBaseFrame}, {"id", id},
            {"lifetime", lifetime},     {"frame_locked", false},  {"metadata", json::array()}};
  // Foxglove's SceneEntity requires every primitive list: the unused ones stay empty.
  for (const char* list : {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"})
    e[list] = json::array();
  e[kind].push_back(std::move(primitive));
  return e;
}
json shape(const Eigen::Vector3d& centre, const Eigen::Quaterniond& q, const Eigen::Vector3d& size, json rgba) {
  return {{"pose", poseJson(centre, q)}, {"size", vector3(size)}, {"color", std::move(rgba)}};
}
json cylinder(const Eigen::Vector3d& centre, const Eigen::Quaterniond& q, const Eigen::Vector3d& size, json rgba) {
  json c = shape(centre, q, size, std::move(rgba));
  c["bottom_scale"] = 1.0, c["top_scale"] = 1.0;
  return c;
}

// An upright object of `spec`'s size centred at `centre`; a 3 cm sphere when its size is unknown.
std::pair<const char*, json> objectShape(const std::optional<ObjectSpec>& spec, const Eigen::Vector3d& centre,
                                         json rgba) {
  const Eigen::Quaterniond up = Eigen::Quaterniond::Identity();
  if (!spec) return {"spheres", shape(centre, up, Eigen::Vector3d::Constant(0.03), std::move(rgba))};
  const Eigen::Vector3d size(spec->diameter_m, spec->diameter_m, spec->height_m);
  return {"cylinders", cylinder(centre, up, size, std::move(rgba))};
}

// The gripper estimate: an ellipsoid of 2 sigma along its covariance's axes, 5 mm
// at least so that a confident estimate stays visible.
json gripperEllipsoid(const Eigen::Vector3d& p, const Eigen::Matrix3d& cov) {
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d sd = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d sym = (cov + cov.transpose()) / 2;  // the log keeps it as the filter had it
  if (sym.allFinite() && !sym.isZero(0)) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(sym);
    axes = eigen.eigenvectors();
    sd = eigen.eigenvalues().cwiseMax(0).cwiseSqrt();
    if (axes.determinant() < 0) axes.col(2) *= -1;  // a rotation
  }
  return shape(p, Eigen::Quaterniond(axes), (4 * sd).cwiseMax(0.005), colour(0.1, 0.9, 0.2, 0.5));
}

json stepScene(const StepRecord& s, const json& lifetime, const RunMcapGeometry& g) {
  const std::uint64_t t = nanoseconds(s.time_s);
  const Eigen::Quaterniond none = Eigen::Quaterniond::Identity();
  json entities = json::array();
  if (s.object && s.object->allFinite()) {  // E(F): the axis at mid-height
    auto [kind, primitive] = objectShape(g.object, *s.object, colour(1, 0.5, 0, s.object_reliable ? 0.7 : 0.3));
    entities.push_back(entity("object", t, lifetime, kind, std::move(primitive)));
  }
  for (std::size_t i = 0; i < s.rois.size(); ++i) {
    const RoiInBase& r = s.rois[i];
    const Eigen::Quaterniond along = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), r.axis);
    json c = cylinder(r.centroid, along, {r.width_m, r.width_m, r.height_m},
                      r.matched ? colour(0.2, 0.9, 0.9, 0.5) : colour(0.9, 0.9, 0.9, 0.3));
    if (r.centroid.allFinite() && r.axis.allFinite())
      entities.push_back(entity("roi/" + std::to_string(i), t, lifetime, "cylinders", std::move(c)));
  }
  if (s.gripper && s.gripper->allFinite())
    entities.push_back(entity("gripper", t, lifetime, "spheres", gripperEllipsoid(*s.gripper, s.gripper_cov)));
  if (s.target && s.target->allFinite())
    entities.push_back(entity("target", t, lifetime, "spheres",
                              shape(*s.target, none, Eigen::Vector3d::Constant(0.015), colour(1, 0.9, 0, 0.9))));
  if (s.true_object && s.true_object->allFinite()) {  // the object's base: its centre is half its height above
    const Eigen::Vector3d centre = *s.true_object + Eigen::Vector3d(0, 0, g.object ? g.object->height_m / 2 : 0);
    auto [kind, primitive] = objectShape(g.object, centre, colour(1, 1, 1, 0.25));
    entities.push_back(entity("true_object", t, lifetime, kind, std::move(primitive)));
  }
  return {{"deletions", json::array()}, {"entities", std::move(entities)}};
}

void addStep(const StepRecord& s, const json& lifetime, const RunMcapGeometry& g, const Channels& c, Messages& out) {
  const std::uint64_t t = nanoseconds(s.time_s);
  auto frame = [&](const char* child, const Eigen::Vector3d& p) {
    if (p.allFinite()) add(out, c.tf, t, transform(t, child, p, Eigen::Quaterniond::Identity()));
  };
  if (s.gripper) frame("gripper_tracked", *s.gripper);
  frame("gripper_commanded", s.commanded);
  frame("gripper_estimated", s.estimated);
  if (s.true_gripper) frame("gripper_true", *s.true_gripper);
  add(out, c.scene, t, stepScene(s, lifetime, g));
}

// The key frame's finite points, every `stride`-th pixel each way.
std::vector<std::uint8_t> packedPoints(const Cloud& cloud, int stride) {
  std::vector<std::uint8_t> data;
  data.reserve(std::size_t(cloud.width / stride + 1) * (cloud.height / stride + 1) * 16);
  for (std::uint32_t v = 0; v < cloud.height; v += stride)
    for (std::uint32_t u = 0; u < cloud.width; u += stride) {
      const PointT& p = cloud.at(u, v);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      std::uint8_t point[16];
      const float xyz[3] = {p.x, p.y, p.z};
      std::memcpy(point, xyz, 12);  // little-endian hosts, as Foxglove reads them
      point[12] = p.r, point[13] = p.g, point[14] = p.b, point[15] = 255;
      data.insert(data.end(), point, point + 16);
    }
  return data;
}

json pointCloud(const Snapshot& s, const std::string& frame_id, std::uint64_t t) {
  const Cloud::Ptr cloud = frameToCloud(s.frame);
  int stride = 2;
  while (std::size_t((cloud->width + stride - 1) / stride) * ((cloud->height + stride - 1) / stride) >
         kRunMcapMaxPoints)
    ++stride;
  const std::uint32_t float32 = 7, uint8 = 1;  // foxglove.NumericType
  json fields = json::array();
  for (const auto& [name, offset, type] :
       std::vector<std::tuple<const char*, int, std::uint32_t>>{{"x", 0, float32},
                                                                {"y", 4, float32},
                                                                {"z", 8, float32},
                                                                {"red", 12, uint8},
                                                                {"green", 13, uint8},
                                                                {"blue", 14, uint8},
                                                                {"alpha", 15, uint8}})
    fields.push_back({{"name", name}, {"offset", offset}, {"type", type}});
  return {{"timestamp", timeJson(t)},
          {"frame_id", frame_id},
          {"pose", poseJson(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity())},
          {"point_stride", 16},
          {"fields", std::move(fields)},
          {"data", base64(packedPoints(*cloud, stride))}};
}

// E1 and E2 where the key frame placed them: the perception's boxes in the gripper basis.
json fingerSpaces(const Snapshot& s, const GripperGeometry& gripper, const json& lifetime, std::uint64_t t) {
  const Eigen::Isometry3d& T = *s.T_base_gripper;
  const Eigen::Quaterniond q(T.linear());
  json entities = json::array();
  for (int f = 1; f <= 2; ++f) {
    const FingerSpace e = fingerSpace(fingerGeometry(gripper, s.opening_m), f);
    const json box = shape(T * ((e.min + e.max) / 2), q, e.max - e.min, colour(0, 0.9, 0.9, 0.3));
    entities.push_back(entity("E" + std::to_string(f), t, lifetime, "cubes", box));
  }
  return {{"deletions", json::array()}, {"entities", std::move(entities)}};
}

void addKeyFrame(const Snapshot& s, const json& lifetime, const RunMcapGeometry& g, const Channels& c, Messages& out) {
  const std::uint64_t t = nanoseconds(s.time_s);
  const std::string camera = s.frame.frame_id.empty() ? "camera" : s.frame.frame_id;
  const Eigen::Isometry3d& T = s.frame.T_base_camera;
  add(out, c.tf, t, transform(t, camera, T.translation(), Eigen::Quaterniond(T.linear())));
  add(out, c.points, t, pointCloud(s, camera, t));
  if (!s.T_base_gripper) return;
  const Eigen::Isometry3d& G = *s.T_base_gripper;
  add(out, c.tf, t, transform(t, "gripper", G.translation(), Eigen::Quaterniond(G.linear())));
  if (g.gripper) add(out, c.scene, t, fingerSpaces(s, *g.gripper, lifetime, t));
}

json logMessage(std::uint64_t t, int level, const std::string& text) {
  return {{"timestamp", timeJson(t)}, {"level", level}, {"message", text},
          {"name", "vsgrasp"},        {"file", ""},     {"line", 0}};
}

void addLog(const RunRecord& r, const Channels& c, Messages& out) {
  const int info = 2, error = 4;  // foxglove.LogLevel
  std::optional<Phase> phase;
  double end_s = r.summary.time_s;
  for (const StepRecord& s : r.steps) {
    if (!phase || s.phase != *phase)
      add(out, c.log, nanoseconds(s.time_s),
          logMessage(nanoseconds(s.time_s), info, "phase " + std::string(toString(s.phase))));
    phase = s.phase;
    if (std::isfinite(s.time_s)) end_s = std::isfinite(end_s) ? std::max(end_s, s.time_s) : s.time_s;
  }
  const Outcome o = r.summary.outcome;
  const std::string text = "outcome: " + std::string(toString(o)) + (isSuccess(o) ? " (success)" : "") +
                           (r.summary.error.empty() ? "" : ": " + r.summary.error);
  add(out, c.log, nanoseconds(end_s), logMessage(nanoseconds(end_s), isSuccess(o) ? info : error, text));
}

Messages runMessages(const RunRecord& r, const RunMcapGeometry& g, const Channels& c) {
  std::vector<double> step_times, key_times;
  for (const StepRecord& s : r.steps)
    if (std::isfinite(s.time_s)) step_times.push_back(s.time_s);
  for (const Snapshot& s : r.snapshots)
    if (std::isfinite(s.time_s)) key_times.push_back(s.time_s);
  std::sort(step_times.begin(), step_times.end()), std::sort(key_times.begin(), key_times.end());
  Messages out;
  for (const StepRecord& s : r.steps) addStep(s, lifetimeUntilNext(step_times, s.time_s), g, c, out);
  for (const Snapshot& s : r.snapshots) addKeyFrame(s, lifetimeUntilNext(key_times, s.time_s), g, c, out);
  addLog(r, c, out);
  // In time order, as a player reads them; at equal times in the order made.
  std::stable_sort(out.begin(), out.end(), [](const Message& a, const Message& b) { return a.time_ns < b.time_ns; });
  return out;
}

mcap::Metadata runMetadata(const RunRecord& r) {
  const RunMetadata& m = r.metadata;
  return {"vsgrasp-run",
          {{"object", m.object},
           {"method", toString(m.method)},
           {"seed", std::to_string(m.seed)},
           {"world", m.world},
           {"profile", m.profile},
           {"faults", m.faults},
           {"model_error_mm", std::to_string(m.model_error_mm)},
           {"vsgrasp_version", m.vsgrasp_version.empty() ? std::string(VSGRASP_VERSION) : m.vsgrasp_version},
           {"outcome", toString(r.summary.outcome)},
           {"error", r.summary.error}}};
}

}  // namespace

RunMcapGeometry runMcapGeometry(const RunMetadata& m) {
  RunMcapGeometry g;
  if (m.config_dir.empty()) return g;
  try {
    g.object = loadObjectCatalog(m.config_dir + "/objects.yaml").find(m.object);
  } catch (const std::exception&) {  // drawn as a sphere
  }
  try {
    RobotModel robot = loadRobotModel(m.config_dir + "/robot.yaml");
    g.gripper = robot.gripper;
    GraspConfig unused;
    applyMethodProfile(loadMethodProfile(m.profile, m.config_dir), unused, robot);
    g.gripper = robot.gripper;       // the margin the run's tracker used
  } catch (const std::exception&) {  // no E1/E2, or robot.yaml's margin
  }
  return g;
}

void writeRunMcap(const RunRecord& r, const std::string& path) { writeRunMcap(r, path, runMcapGeometry(r.metadata)); }

void writeRunMcap(const RunRecord& r, const std::string& path, const RunMcapGeometry& geometry) {
  try {
    mcap::McapWriteOptions o;
    o.profile = "";  // not ros2: Foxglove's own schemas
    o.compression = "zstd";
    o.chunk_bytes = 1u << 20;  // a few chunks to a run: Foxglove seeks by chunk
    o.library = std::string("vsgrasp ") + VSGRASP_VERSION;
    mcap::McapWriter w(path, o);
    const Channels c = addChannels(w);
    for (const Message& m : runMessages(r, geometry, c))
      w.write(m.channel, m.time_ns, m.time_ns, reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size());
    w.addMetadata(runMetadata(r));
    w.close();
  } catch (const std::exception& e) {
    throw Error(path + ": cannot write the run's MCAP: " + e.what());
  }
}

}  // namespace vsgrasp
