// `vsgrasp info PATH [--organise SPEC] [--topic TOPIC] [--camera-profile NAME] [--json]`: what a PCD file, TUM
// folder, PNG pair or ROS bag holds, and the depth noise the ROI stage would measure on it.
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "command_registry.h"
#include "frame_options.h"
#include "threshold_report.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/intrinsics_estimation.h"
#include "vsgrasp/clouds/pcd_io.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

struct InfoOptions : CommonOptions {
  std::string path;
};

struct Info {
  std::string source;
  int width = 0, height = 0;
  bool organized = true;
  long frames = 1;
  DepthStats stats;
  std::optional<PinholeIntrinsics> k;
  std::string intrinsics_origin;
  double fit_rms_px = NAN;
  std::vector<std::string> fields;
  std::optional<OrganiseStats> organised;  // re-projected with --organise
  std::string hint;
  std::optional<EdgeThresholdReport> noise;  // organised frames with intrinsics
  RoiParams noise_params;                    // what it was measured with
};

// The depth noise the ROI stage would measure on this frame, and its thresholds
// (with --camera-profile's noise model, or perception.yaml's).
void measureNoise(Info& info, const cv::Mat& depth, double fx, const std::string& camera_profile) {
  if (!(fx > 1.0) || depth.empty()) return;
  info.noise_params = loadRoiParams(defaultConfigDir() + "/perception.yaml", camera_profile);
  info.noise_params.edges.mode = DepthEdgeParams::Mode::NoiseScaled;
  info.noise = thresholdsForFrame(depth, fx, info.noise_params.edges);
}

constexpr const char* kOrganiseHint =
    "unorganised cloud: no pixel grid, so no intrinsics and no segmentation; if it lists the points of a pinhole "
    "camera frame, re-project it with --organise kinect (Kinect v1: 525,525,319.5,239.5,640,480) or --organise "
    "fx,fy,cx,cy,W,H";

// Unorganised clouds have no image: report z statistics and no intrinsics,
// unless --organise gives them a pixel grid.
Info infoOfPcd(const std::string& path, const std::optional<PinholeIntrinsics>& organise,
               const std::string& camera_profile) {
  Info info;
  PcdContents pcd = readPcd(path);
  info.source = "PCD file " + path;
  info.fields = pcd.fields;
  if (!pcd.cloud->isOrganized() && organise) {
    pcd = readOrganizedPcd(path, organise);
    info.organised = pcd.organised;
    info.source += " (unorganised, re-projected with --organise)";
  }
  info.width = int(pcd.cloud->width);
  info.height = int(pcd.cloud->height);
  info.organized = pcd.cloud->isOrganized();
  if (info.organised) {
    info.k = *organise;
    info.intrinsics_origin = "given by --organise";
    const RgbdFrame f = cloudToFrame(*pcd.cloud, *organise, path);
    info.stats = depthStats(f.depth);
    measureNoise(info, f.depth, organise->fx, camera_profile);
  } else if (info.organized) {
    const IntrinsicsEstimate e = estimateIntrinsics(*pcd.cloud, path);
    info.k = e.intrinsics;
    info.intrinsics_origin = "estimated from the XYZ grid";
    info.fit_rms_px = std::max(e.rms_u_px, e.rms_v_px);
    const RgbdFrame f = cloudToFrame(*pcd.cloud, e.intrinsics, path);
    info.stats = depthStats(f.depth);
    measureNoise(info, f.depth, e.intrinsics.fx, camera_profile);
  } else {
    cv::Mat z(1, int(pcd.cloud->size()), CV_32FC1);
    for (std::size_t i = 0; i < pcd.cloud->size(); ++i) z.at<float>(0, int(i)) = (*pcd.cloud)[i].z;
    info.stats = depthStats(z);
    info.hint = kOrganiseHint;
  }
  return info;
}

Info infoOfSource(const InfoOptions& o) {
  const std::string& path = o.path;
  auto source = openFrameSource(path, o.frameSource());
  auto frame = source->next();
  if (!frame) throw Error(path + ": holds no frames");
  Info info;
  info.source = source->describe();
  info.frames = source->size();
  info.width = frame->width();
  info.height = frame->height();
  info.k = frame->intrinsics;
  info.intrinsics_origin = "from the source";
  info.stats = depthStats(frame->depth);
  measureNoise(info, frame->depth, frame->intrinsics.fx, o.camera_profile);
  return info;
}

void runFileInfo(const InfoOptions& o) {
  const std::string& path = o.path;
  const std::optional<PinholeIntrinsics> k = organiseIntrinsics(o.organise);  // bad spec: fail first
  // An unknown profile fails even where no noise is measured (unorganised clouds).
  if (!o.camera_profile.empty()) loadRoiParams(defaultConfigDir() + "/perception.yaml", o.camera_profile);
  std::error_code ec;
  const bool pcd_file = fs::is_regular_file(path, ec) && fs::path(path).extension() == ".pcd";
  const Info info = pcd_file ? infoOfPcd(path, k, o.camera_profile) : infoOfSource(o);
  if (o.json) {
    nlohmann::json j;
    j["path"] = path;
    j["width"] = info.width;
    j["height"] = info.height;
    j["organized"] = info.organized;
    j["frames"] = info.frames;
    j["valid_fraction"] = info.stats.valid_fraction;
    j["depth_min_m"] = number(info.stats.min_m);
    j["depth_median_m"] = number(info.stats.median_m);
    j["depth_max_m"] = number(info.stats.max_m);
    for (const char* key : {"fx", "fy", "cx", "cy"}) j[key] = nullptr;
    if (info.k) {
      j["fx"] = info.k->fx;
      j["fy"] = info.k->fy;
      j["cx"] = info.k->cx;
      j["cy"] = info.k->cy;
      j["intrinsics_origin"] = info.intrinsics_origin;
    }
    if (std::isfinite(info.fit_rms_px)) j["intrinsics_fit_rms_px"] = info.fit_rms_px;
    if (!info.fields.empty()) j["fields"] = info.fields;
    if (info.organised)
      j["organise"] = {{"input_points", info.organised->input},
                       {"pixels_filled", info.organised->placed},
                       {"collisions", info.organised->collisions},
                       {"dropped_invalid", info.organised->dropped_invalid},
                       {"dropped_outside", info.organised->dropped_outside},
                       {"dropped", info.organised->dropped_invalid + info.organised->dropped_outside}};
    if (!info.hint.empty()) j["hint"] = info.hint;
    if (info.noise) j["depth_noise"] = thresholdReportJson(*info.noise, info.noise_params);
    printJson(j);
    return;
  }
  std::printf("%s\n", info.source.c_str());
  std::printf("  size         %d x %d (%s)\n", info.width, info.height, info.organized ? "organised" : "unorganised");
  if (info.frames != 1) std::printf("  frames       %ld\n", info.frames);
  std::printf("  valid depth  %.1f %% (%zu points)\n", 100.0 * info.stats.valid_fraction, info.stats.valid);
  std::printf("  depth        min %.3f  median %.3f  max %.3f m\n", info.stats.min_m, info.stats.median_m,
              info.stats.max_m);
  if (info.k)
    std::printf("  intrinsics   fx %.2f  fy %.2f  cx %.2f  cy %.2f px (%s)\n", info.k->fx, info.k->fy, info.k->cx,
                info.k->cy, info.intrinsics_origin.c_str());
  if (std::isfinite(info.fit_rms_px)) std::printf("  fit residual %.3f px rms\n", info.fit_rms_px);
  if (!info.fields.empty()) {
    std::string f;
    for (const auto& s : info.fields) f += (f.empty() ? "" : " ") + s;
    std::printf("  fields       %s\n", f.c_str());
  }
  if (info.organised) std::printf("  organised    %s\n", describe(*info.organised, *info.k).c_str());
  if (!info.hint.empty()) std::printf("  hint         %s\n", info.hint.c_str());
  if (info.noise) std::printf("  %s\n", describe(*info.noise, DepthEdgeParams::Mode::NoiseScaled).c_str());
}

const CommandRegistration kInfoCommand{
    {"info", "Describe a PCD file, a PCD or TUM RGB-D folder, a PNG-pair folder or a ROS bag", kJson | kRoiFrameSource},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<InfoOptions>();
      cmd.add_option("PATH", o->path, "file or folder")->required();
      cmd.callback([o] { runFileInfo(*o); });
      return o.get();
    }};

}  // namespace

}  // namespace vsgrasp::cli
