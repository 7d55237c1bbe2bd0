// `vsgrasp demo [--out DIR]`: the most complete pipeline available on a frame
// the project generates itself (a table scene ray-cast without noise).
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/segmentation_debug.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {
void run(const std::string& out) {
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
}
}  // namespace

void addDemoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "Run the pipeline on a generated table-top frame");
  auto out = std::make_shared<std::string>("vsgrasp_demo");
  cmd->add_option("--out", *out, "output folder")->capture_default_str();
  cmd->callback([out] { run(*out); });
}

}  // namespace vsgrasp::cli
