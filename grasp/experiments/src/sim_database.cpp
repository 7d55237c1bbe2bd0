#include "vsgrasp/experiments/sim_database.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/fnv1a.h"
#include "vsgrasp/experiments/sim_trial.h"
#include "vsgrasp/sim/sim_cell.h"

namespace fs = std::filesystem;

namespace vsgrasp {

std::string defaultCacheDir() {
  if (const char* c = std::getenv("VSGRASP_CACHE_DIR"); c && *c) return c;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/vsgrasp";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/vsgrasp";
  return (fs::temp_directory_path() / "vsgrasp-cache").string();
}

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw Error(p.string() + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

ReferenceDatabase simulatedReferenceDatabase(const std::string& name, const SimDatabaseOptions& o,
                                             std::string* cache_file, bool* was_cached) {
  const std::string cfg_dir = o.config_dir.empty() ? defaultConfigDir() : o.config_dir;
  const ObjectCatalog objects = loadObjectCatalog(cfg_dir + "/objects.yaml");
  const ObjectSpec& object = objects.find(name);
  SimConfig sim = loadSimConfig(cfg_dir);
  const SimConfig yaml = sim;
  RobotModel robot = loadRobotModel(cfg_dir + "/robot.yaml");
  const Eigen::Vector3d scene_mount = robot.pan_tilt.pan_axis_in_base;
  GraspConfig unused;
  const MethodProfile profile = loadMethodProfile(o.profile, cfg_dir);
  applyMethodProfile(profile, unused, robot);
  applyMethodProfile(profile, sim, robot);
  const DetectorParams p = loadDetectorParams(perceptionConfig(cfg_dir, profile));
  // Everything the references depend on goes into the key; a moved camera too (the
  // configs' own mount keeps the key it always had).
  std::string key = "vsgrasp-sim-db-v1 " + name + " " + std::to_string(o.frames) + " " + std::to_string(o.seed);
  if (*sim.pan_axis_m != scene_mount || sim.pan_home_rad != yaml.pan_home_rad ||
      sim.tilt_home_rad != yaml.tilt_home_rad) {
    char mount[160];
    std::snprintf(mount, sizeof mount, " mount %.17g %.17g %.17g home %.17g %.17g", sim.pan_axis_m->x(),
                  sim.pan_axis_m->y(), sim.pan_axis_m->z(), sim.pan_home_rad, sim.tilt_home_rad);
    key += mount;
  }
  if (profile.perception)  // the fields it sets change the references (e.g. features.upsample)
    for (const std::string& k : profile.perception->keys()) key += " " + k + "=" + profile.perception->text(k);
  std::uint64_t h = fnv1a(key);
  h = fnv1a(slurp(sim.scene_path), h);
  for (const auto& f : {"sim.yaml", "perception.yaml", "camera_profiles.yaml", "objects.yaml"})
    h = fnv1a(slurp(fs::path(cfg_dir) / f), h);
  const fs::path assets = fs::path(sim.scene_path).parent_path() / "assets";
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(assets, ec)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) h = fnv1a(f.filename().string() + slurp(f), h);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", (unsigned long long)h);
  const fs::path dir = o.cache_dir.empty() ? defaultCacheDir() : o.cache_dir;
  const fs::path file = dir / (name + "-" + hex + ".vsdb");
  if (cache_file) *cache_file = file.string();
  if (fs::is_regular_file(file, ec)) {
    try {
      ReferenceDatabase db = ReferenceDatabase::load(file.string());
      if (was_cached) *was_cached = true;
      return db;
    } catch (const Error& e) {  // a damaged cache entry is rebuilt, not trusted
      if (!o.quiet) std::fprintf(stderr, "%s: unreadable cached database (%s); rebuilding\n", file.c_str(), e.what());
    }
  }
  if (was_cached) *was_cached = false;
  if (!o.quiet)
    std::fprintf(stderr, "building the reference database of %s from %d simulated frames (cached in %s)\n",
                 name.c_str(), o.frames, dir.c_str());
  SimCell cell(sim, objects, o.seed);
  RoiExtractor rois(p.roi);
  auto features = makeFeatureDetector(p.features);
  ReferenceDatabase db;
  db.object = object.name;
  db.feature_params = p.features;
  for (int i = 0; i < o.frames; ++i) {
    cell.placeObject(object.name);  // moved around the grasping area, as in the paper
    cell.world().step(25);
    auto ref = makeReference(cell.grab(), object, rois, *features, p.roi_margin_px);
    if (ref && ref->features.keypoints.size() >= 4) {
      ref->source = "sim frame " + std::to_string(i);
      db.references.push_back(std::move(*ref));
    }
  }
  if (db.references.empty())
    throw Error("simulated database of '" + name + "': no frame gave a reference (" + std::to_string(o.frames) +
                " frames)");
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the cache folder: " + ec.message());
  db.save(file.string());
  return db;
}

ReferenceDatabase simulatedDatabaseOfAllObjects(const SimDatabaseOptions& o, int* built) {
  const std::string cfg_dir = o.config_dir.empty() ? defaultConfigDir() : o.config_dir;
  const ObjectCatalog objects = loadObjectCatalog(cfg_dir + "/objects.yaml");
  ReferenceDatabase all;
  if (built) *built = 0;
  for (std::size_t i = 0; i < objects.objects.size(); ++i) {
    SimDatabaseOptions oi = o;
    oi.seed = o.seed + i;  // the first object's references are those of a one-object database
    bool cached = true;
    all.add(simulatedReferenceDatabase(objects.objects[i].name, oi, nullptr, &cached));
    if (built && !cached) ++*built;
  }
  return all;
}

}  // namespace vsgrasp
