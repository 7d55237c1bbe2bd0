// `vsgrasp demo [--out DIR]`: the most complete pipeline available on a frame
// the project generates itself (a table scene ray-cast without noise).
#include <filesystem>
#include <iostream>

#include "command_registry.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/object_detector.h"
#include "vsgrasp/perception/segmentation_debug.h"
#if VSGRASP_WITH_SIM
#include "vsgrasp/sim/sim_cell.h"
#endif

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

#if VSGRASP_WITH_SIM
// The simulated part: references of the bottle moved around the grasping
// area, then detection and the position filter on a new placement.
void runSimulated(const std::string& out, int references, std::uint64_t seed) {
  const std::string cfg = defaultConfigDir();
  const ObjectCatalog objects = loadObjectCatalog(cfg + "/objects.yaml");
  const ObjectSpec& bottle = objects.defaultObject();
  const DetectorParams p = loadDetectorParams(cfg + "/perception.yaml");
  SimCell cell(loadSimConfig(cfg), objects, seed);
  RoiExtractor rois(p.roi);
  auto features = makeFeatureDetector(p.features);
  ReferenceDatabase db;
  db.object = bottle.name;
  db.feature_params = p.features;
  for (int i = 0; i < references; ++i) {
    cell.placeObject(bottle.name);
    cell.world().step(25);
    auto ref = makeReference(cell.grab(), bottle, rois, *features, p.roi_margin_px);
    if (ref && ref->features.keypoints.size() >= 4) db.references.push_back(std::move(*ref));
  }
  std::printf("demo (sim): database of %zu references of %s from %d simulated frames\n", db.references.size(),
              bottle.name.c_str(), references);
  const Eigen::Vector3d base = cell.placeObject(bottle.name);
  const Eigen::Vector3d truth = base + Eigen::Vector3d(0, 0, bottle.height_m / 2);
  ObjectDetector detector(p, bottle, db, seed);
  PositionFilter filter(loadPositionFilterParams(cfg + "/perception.yaml"));
  SimCamera camera(cell);
  const double t0 = cell.world().time();
  std::optional<PositionEstimate> estimate;
  int frames = 0, with_detection = 0;
  RgbdFrame last;
  for (; frames < 150; ++frames) {  // 5 s of simulated time at 30 Hz
    last = camera.grab();
    const FrameDetections d = detector.detect(last);
    with_detection += !d.detections.empty();
    for (const auto& x : d.detections) filter.add(x);
    estimate = filter.estimate(last.stamp_s);
    if (estimate && estimate->reliable) break;
  }
  writePngPair((fs::path(out) / "sim_frame").string(), last);
  if (!estimate || !estimate->reliable) {
    std::printf("demo (sim): no reliable estimate after %d frames (%d with a detection)\n", frames, with_detection);
    return;
  }
  const double err_mm = 1000 * (estimate->position.head<2>() - truth.head<2>()).norm();
  std::printf(
      "demo (sim): reliable after %.2f s (%d frames, %d with a detection), Q = %.4f; "
      "estimate (%.3f, %.3f, %.3f) m, truth (%.3f, %.3f, %.3f) m, horizontal error %.1f mm\n",
      last.stamp_s - t0, frames + 1, with_detection, estimate->q, estimate->position.x(), estimate->position.y(),
      estimate->position.z(), truth.x(), truth.y(), truth.z(), err_mm);
}
#else
void runSimulated(const std::string&, int, std::uint64_t) {
  throw Error("demo: the simulated part needs a vsgrasp built with VSGRASP_WITH_SIM=ON (run with --no-sim)");
}
#endif

void runDemo(const std::string& out, bool sim, int references, std::uint64_t seed) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error(out + ": cannot create output folder: " + ec.message());
  RgbdFrame frame = demoTableScene().render(defaultSyntheticIntrinsics(), demoCameraPose());
  const std::string pcd = (fs::path(out) / "frame.pcd").string();
  writePcd(pcd, *frameToCloud(frame));
  writePngPair((fs::path(out) / "frame").string(), frame);
  const PcdContents back = readOrganizedPcd(pcd);
  const DepthStats s = depthStats(frame.depth);
  std::printf("demo: rendered %dx%d table scene, %.1f %% valid depth (%.3f..%.3f m)\n", s.width, s.height,
              100.0 * s.valid_fraction, s.min_m, s.max_m);
  std::printf("demo: wrote %s (%u x %u organised) and %s/frame/{color,depth}.png + camera_info.yaml\n", pcd.c_str(),
              back.cloud->width, back.cloud->height, out.c_str());

  // Regions of interest from depth edges (paper section III) on the frame read back.
  RoiExtractor extractor(loadRoiParams(defaultConfigDir() + "/perception.yaml"));
  const RgbdFrame read = cloudToFrame(*back.cloud, frame.intrinsics, pcd);
  const RoiResult r = extractor.extract(read);
  for (const auto& [stem, image] : renderSegmentationFigure(read.color, r).panels)
    writeImage((fs::path(out) / (stem + ".png")).string(), image);
  std::printf("demo: %d superpixels, %zu ROIs in %.2f ms\n", r.superpixels.count, r.rois.size(), r.times.total_ms);
  for (std::size_t i = 0; i < r.rois.size(); ++i)
    std::printf("demo: roi %zu: %d px, width %.3f m, height %.3f m, %.2f m away\n", i + 1, r.rois[i].pixel_count,
                r.rois[i].width_m, r.rois[i].height_m, r.rois[i].centroid.norm());
  std::printf("demo: segmentation figure in %s/1_depth_image.png ... 6_detected_rois.png\n", out.c_str());
  if (sim) runSimulated(out, references, seed);
}
}  // namespace

const CommandRegistration kDemoCommand{
    {"demo", "The pipeline so far: ROIs on a generated frame; detection and position filter in the simulation", 0},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto out = std::make_shared<std::string>("vsgrasp_demo");
      auto no_sim = std::make_shared<bool>(false);
      auto refs = std::make_shared<int>(50);  // the paper: 50 RGB-D images per object
      auto seed = std::make_shared<std::uint64_t>(1);
      cmd->add_option("--out", *out, "output folder")->capture_default_str();
      cmd->add_flag("--no-sim", *no_sim, "only the generated frame, no MuJoCo");
      cmd->add_option("--references", *refs, "simulated frames for the reference database")
          ->check(CLI::Range(1, 500))
          ->capture_default_str();
      cmd->add_option("--seed", *seed, "simulation seed")->capture_default_str();
      cmd->callback([out, no_sim, refs, seed] { runDemo(*out, !*no_sim, *refs, *seed); });
      return nullptr;
    }};

}  // namespace vsgrasp::cli
