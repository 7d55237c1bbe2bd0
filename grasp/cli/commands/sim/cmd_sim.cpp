// `vsgrasp sim make-assets|snapshot|arm-error` and `vsgrasp bench sim` (built with VSGRASP_WITH_SIM).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <iostream>

#include "command_registry.h"
#include "sim_options.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/sim/sim_assets.h"
#include "vsgrasp/sim/sim_cell.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

// sim.yaml with the command line's overrides: --scene (a path as given) and --sensor.
SimConfig simConfigWith(const std::string& config_dir, const std::string& scene, const std::string& sensor) {
  SimConfig c = loadSimConfig(config_dir);
  if (!scene.empty()) {
    if (!fs::is_regular_file(scene)) throw Error(scene + ": no such scene file (--scene)");
    c.scene_path = fs::absolute(scene).string();
  }
  if (!sensor.empty()) c.sensor_model = parseDepthSensorKind(sensor);
  return c;
}

namespace {

struct SnapshotOptions : CommonOptions {
  std::vector<std::string> objects;  // empty: objects.yaml default_object
  std::string out = "sim_snapshot", scene, sensor;
  std::uint64_t seed = 1;
  bool no_noise = false;
};

// objects.yaml beside the frame: each placed object's cylinder in the camera's
// optical frame and how much of it is seen (scripts/sim_rois.py scores ROIs with it).
void writeObjectsInView(const std::string& path, const std::vector<ObjectInView>& views) {
  std::string y =
      "# Ground truth of the placed objects, camera optical frame (x right, y down, z forward), m.\n"
      "# base_m: centre of the base; axis: unit, base to top; visible_fraction: of the camera-facing\n"
      "# side and top (2 mm grid), the part the noise-free depth shows; visible_px: pixels seen.\n"
      "objects:\n";
  char b[512];
  for (const ObjectInView& v : views) {
    std::snprintf(b, sizeof b,
                  "  - name: %s\n    base_m: [%.4f, %.4f, %.4f]\n    axis: [%.4f, %.4f, %.4f]\n"
                  "    radius_m: %.4f\n    height_m: %.4f\n    visible_fraction: %.3f\n    visible_px: %d\n",
                  v.name.c_str(), v.base_m.x(), v.base_m.y(), v.base_m.z(), v.axis.x(), v.axis.y(), v.axis.z(),
                  v.radius_m, v.height_m, v.visible_fraction, v.visible_px);
    y += b;
  }
  writeFileAtomically(path, y);
}

void runSnapshot(const SnapshotOptions& o) {
  const ObjectCatalog objects = loadObjectCatalog(o.config_dir + "/objects.yaml");
  const std::vector<std::string> names =
      o.objects.empty() ? std::vector<std::string>{objects.defaultObject().name} : o.objects;
  for (const auto& name : names) objects.find(name);
  SimCell cell(simConfigWith(o.config_dir, o.scene, o.sensor), objects, o.seed);
  const std::vector<Eigen::Vector3d> at = cell.placeObjects(names);
  cell.world().step(50);  // let them settle on the table (0.1 s)
  const auto t0 = std::chrono::steady_clock::now();
  const RgbdFrame f = cell.grab(!o.no_noise);
  const double ms = msSince(t0);
  const std::vector<ObjectInView> views = cell.objectsInView(names);
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw Error(o.out + ": cannot create output folder: " + ec.message());
  writePngPair(o.out, f);  // color.png, depth.png (16-bit mm), camera_info.yaml
  writePcd((fs::path(o.out) / "frame.pcd").string(), *frameToCloud(f));
  writeObjectsInView((fs::path(o.out) / "objects.yaml").string(), views);
  const DepthStats s = depthStats(f.depth);
  std::string placed;
  for (std::size_t i = 0; i < at.size(); ++i) {
    char b[160];
    std::snprintf(b, sizeof b, "%s%s at (%.3f, %.3f) m, %.0f %% seen", i ? ", " : "", names[i].c_str(), at[i].x(),
                  at[i].y(), 100 * views[i].visible_fraction);
    placed += b;
  }
  std::printf(
      "sim snapshot: %s, seed %llu, %s depth model, %dx%d, %.1f %% valid depth (%.3f..%.3f m), rendered in %.1f ms\n",
      placed.c_str(), (unsigned long long)o.seed, o.no_noise ? "no" : toString(cell.config().sensor_model), s.width,
      s.height, 100 * s.valid_fraction, s.min_m, s.max_m, ms);
  std::printf("wrote %s/{color.png, depth.png, camera_info.yaml, frame.pcd, objects.yaml}\n", o.out.c_str());
}

struct ArmErrorOptions : CommonOptions {
  int moves = 200;
  std::uint64_t seed = 1;
  std::string world = "harsh";
};

void runArmError(const ArmErrorOptions& o) {
  SimConfig cfg = loadSimConfig(o.config_dir, o.world);
  cfg.arm_error.seed += o.seed;
  const ObjectCatalog objects = loadObjectCatalog(o.config_dir + "/objects.yaml");
  SimCell cell(cfg, objects, o.seed);
  cell.placeObject(objects.defaultObject().name);
  SimArm arm(cell.world(), cfg.arm_error, cfg.arm_motion);
  arm.reset(cfg.arm_home_rad);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> ux(0.40, 0.60), uy(-0.15, 0.15), uz(0.05, 0.25);  // around the grasping area
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = Eigen::Vector3d::UnitY();  // x_G across the opening, horizontal
  T.linear().col(1) = -Eigen::Vector3d::UnitZ();
  T.linear().col(2) = -Eigen::Vector3d::UnitX();  // z_G back to the wrist: approach along +x
  std::vector<double> err_mm;
  int unreachable = 0;
  const double wall0 = double(std::clock()) / CLOCKS_PER_SEC;
  for (int i = 0; i < o.moves; ++i) {
    T.translation() = Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
    try {
      arm.commandPose(T);
    } catch (const Error&) {
      ++unreachable;
      continue;
    }
    for (int k = 0; k < 1500; ++k) {  // up to 30 s to get there and settle
      cell.world().step(10);
      if (!arm.state().moving && k > 25) break;
    }
    err_mm.push_back(1000 * (arm.truePose().translation() - T.translation()).norm());
  }
  if (err_mm.empty()) throw Error("sim arm-error: no commanded pose was reachable");
  std::vector<double> s = err_mm;
  std::sort(s.begin(), s.end());
  double mean = 0;
  for (double e : s) mean += e / double(s.size());
  double var = 0;
  for (double e : s) var += (e - mean) * (e - mean) / double(std::max<std::size_t>(1, s.size() - 1));
  // ISO 9283's figure for a spread of attained positions: mean distance + 3 standard deviations.
  const double rp = mean + 3 * std::sqrt(var);
  auto q = [&](double f) { return s[std::min(s.size() - 1, std::size_t(f * double(s.size() - 1) + 0.5))]; };
  const double cpu_s = double(std::clock()) / CLOCKS_PER_SEC - wall0;
  if (o.json) {
    printJson({{"world", o.world},
               {"moves", s.size()},
               {"unreachable", unreachable},
               {"mean_mm", mean},
               {"p50_mm", q(0.5)},
               {"p90_mm", q(0.9)},
               {"max_mm", s.back()},
               {"mean_plus_3std_mm", rp},
               {"cpu_s", cpu_s}});
    return;
  }
  std::printf(
      "%s world: end-effector error over %zu moves (%d unreachable): mean %.1f mm, p50 %.1f, p90 %.1f, max %.1f mm, "
      "mean + 3 std %.1f mm (ISO 9283 style) (%.1f s CPU)\n",
      o.world.c_str(), s.size(), unreachable, mean, q(0.5), q(0.9), s.back(), rp, cpu_s);
}

void runBenchSim(double seconds, bool json, const std::string& config_dir, const std::string& sensor) {
  const ObjectCatalog objects = loadObjectCatalog(config_dir + "/objects.yaml");
  SimCell cell(simConfigWith(config_dir, "", sensor), objects, 1);
  cell.placeObject(objects.defaultObject().name);
  SimCamera camera(cell);
  camera.grab();  // the first frame creates the GL context: not timed
  const double t0 = cell.world().time();
  const auto w0 = std::chrono::steady_clock::now();
  int frames = 0;
  while (cell.world().time() - t0 < seconds) camera.grab(), ++frames;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  const double sim = cell.world().time() - t0, ratio = sim / wall;
  if (json)
    printJson({{"sim_s", sim},
               {"wall_s", wall},
               {"frames", frames},
               {"realtime_factor", ratio},
               {"sensor", toString(cell.config().sensor_model)}});
  else
    std::printf(
        "simulated %.2f s with a 30 Hz RGB-D frame rendered each period (%d frames, %s depth model on) in %.2f s: "
        "%.2fx real time\n",
        sim, frames, toString(cell.config().sensor_model), wall, ratio);
}

struct BenchSimOptions : CommonOptions {
  double seconds = 5.0;
  std::string sensor;
};

struct MakeAssetsOptions : CommonOptions {
  std::string out;  // empty: CONFIG_DIR/sim/assets
};

const CommandRegistration kBenchSimCommand{
    {"bench sim", "Simulated seconds per wall second with the 30 Hz camera rendering every frame", kConfigDir | kJson,
     "print the figures as JSON"},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<BenchSimOptions>();
      cmd.add_option("--seconds", o->seconds, "simulated time")->check(CLI::Range(0.1, 3600.0))->capture_default_str();
      cmd.add_option("--sensor", o->sensor, kSensorHelp);
      cmd.callback([o] { runBenchSim(o->seconds, o->json, o->config_dir, o->sensor); });
      return o.get();
    }};

const CommandRegistration kSimGroup{{"sim", "The MuJoCo simulation of the robot, camera and objects"}};

const CommandRegistration kSimMakeAssetsCommand{
    {"sim make-assets", "Write the cylinder mesh and label textures the scene uses", kConfigDir},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<MakeAssetsOptions>();
      cmd.add_option("--out", o->out, "assets folder (default: CONFIG_DIR/sim/assets)");
      cmd.callback([o] {
        const std::string out = o->out.empty() ? o->config_dir + "/sim/assets" : o->out;
        writeSimAssets(out, loadObjectCatalog(o->config_dir + "/objects.yaml"));
        std::printf("wrote cylinder.obj and the label textures to %s\n", out.c_str());
      });
      return o.get();
    }};

const CommandRegistration kSimSnapshotCommand{
    {"sim snapshot",
     "One simulated RGB-D frame: colour PNG, 16-bit depth PNG (mm), PCD, camera_info, objects' ground truth",
     kConfigDir},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<SnapshotOptions>();
      cmd.add_option("--seed", o->seed, "placement and noise seed")->capture_default_str();
      cmd.add_option("--object", o->objects,
                     "object(s) to place (configs/objects.yaml), comma-separated; default: its default_object")
          ->delimiter(',');
      cmd.add_option("--scene", o->scene,
                     "MJCF scene file instead of sim.yaml's scene (e.g. configs/sim/d4xx_table_scene.xml)");
      cmd.add_option("--sensor", o->sensor, kSensorHelp);
      cmd.add_option("--out", o->out, "output folder")->capture_default_str();
      cmd.add_flag("--no-noise", o->no_noise, "perfect depth (no sensor model)");
      cmd.callback([o] { runSnapshot(*o); });
      return o.get();
    }};

const CommandRegistration kSimArmErrorCommand{
    {"sim arm-error", "End-effector error distribution of the simulated low-accuracy arm", kConfigDir | kJson,
     "print the statistics as JSON"},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<ArmErrorOptions>();
      cmd.add_option("--moves", o->moves, "random commanded poses")
          ->check(CLI::Range(1, 100000))
          ->capture_default_str();
      cmd.add_option("--seed", o->seed, "seed")->capture_default_str();
      cmd.add_option("--world", o->world, kWorldHelp)->capture_default_str();
      cmd.callback([o] { runArmError(*o); });
      return o.get();
    }};

}  // namespace

}  // namespace vsgrasp::cli
