// `vsgrasp segment FRAME [--object NAME] [--out DIR] [--json]`: regions of
// interest from depth edges (paper §III) with the figure's six images.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "command_registry.h"
#include "frame_options.h"
#include "threshold_report.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/perception/segmentation_debug.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

struct SegmentOptions : CommonOptions {
  std::string frame, object, out, profile = kDefaultProfile;
  int column = -1;
};

nlohmann::json roiJson(const Roi& r, std::size_t i) {
  return {{"id", i + 1},
          {"bbox", {r.bbox.x, r.bbox.y, r.bbox.width, r.bbox.height}},
          {"pixels", r.pixel_count},
          {"centroid_m", {r.centroid.x(), r.centroid.y(), r.centroid.z()}},
          {"axis", {r.axis.x(), r.axis.y(), r.axis.z()}},
          {"width_m", r.width_m},
          {"height_m", r.height_m},
          {"support",
           {{"kind", toString(r.support.kind)},
            {"region", r.support.region},
            {"bottom_m", std::isfinite(r.support.bottom_m) ? nlohmann::json(r.support.bottom_m) : nlohmann::json()}}}};
}

// {edges, superpixels, ..., total}, in ms.
nlohmann::json stageTimesJson(const RoiStageTimes& t) {
  nlohmann::json j = nlohmann::json::object();
  for (const RoiStage& st : kRoiStages) j[st.key] = t.*st.ms;
  j["total"] = t.total_ms;
  return j;
}

nlohmann::json regionSupportJson(const RoiResult& r, bool required) {
  nlohmann::json dropped = nlohmann::json::array();
  for (std::size_t i = 0; i < r.unsupported.size(); ++i) dropped.push_back(roiJson(r.unsupported[i], i));
  const FoundPlane& pl = r.region_support.plane;
  return {
      {"required", required},
      {"plane", r.region_support.plane_found ? nlohmann::json{{"normal", {pl.normal.x(), pl.normal.y(), pl.normal.z()}},
                                                              {"d_m", pl.d},
                                                              {"pixels", pl.pixels}}
                                             : nlohmann::json()},
      {"below", r.region_support.below},
      {"none", r.region_support.none},
      {"dropped", dropped}};
}

void runSegment(const SegmentOptions& o) {
  const MethodProfile profile = loadMethodProfile(o.profile, o.config_dir);
  const RoiParams params = loadRoiParams(perceptionConfig(o.config_dir, profile), o.camera_profile);
  RoiExtractor extractor(params);
  if (!o.object.empty()) extractor.setObject(loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object));
  auto source = openFrameSource(o.frame, o.frameSource());
  const auto frame = source->next();
  if (!frame) throw Error(o.frame + ": holds no frames");
  const RoiResult r = extractor.extract(*frame);

  nlohmann::json rois = nlohmann::json::array();
  for (std::size_t i = 0; i < r.rois.size(); ++i) rois.push_back(roiJson(r.rois[i], i));
  const SizeBounds b = extractor.bounds();
  nlohmann::json doc = {
      {"frame", o.frame},
      {"profile", profile.name},
      {"object", o.object.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.object)},
      {"threshold_mode", toString(params.edges.mode)},
      {"axis_from", upInCamera(*frame) && params.filter.axis != RoiFilterParams::Axis::Pca ? "gravity" : "pca"},
      {"bounds",
       {{"pixels", {b.min_pixels, b.max_pixels}},
        {"width_m", {b.min_width_m, b.max_width_m}},
        {"height_m", {b.min_height_m, b.max_height_m}}}},
      {"noise", thresholdReportJson(r.thresholds, params)},
      {"superpixels", r.superpixels.count},
      {"junction_split",
       {{"patches", r.junctions.patches},
        {"concave_links", r.junctions.concave_links},
        {"split_superpixels", r.junctions.split_superpixels},
        {"new_superpixels", r.junctions.new_superpixels}}},
      {"times_ms", stageTimesJson(r.times)},
      {"rois", rois},
      {"region_support", regionSupportJson(r, params.region_support.require_support)}};

  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec) throw Error(o.out + ": cannot create output folder: " + ec.message());
    const SegmentationFigure fig = renderSegmentationFigure(frame->color, r);
    for (const auto& [stem, image] : fig.panels) writeImage((fs::path(o.out) / (stem + ".png")).string(), image);
    writeImage((fs::path(o.out) / "roi_labels.png").string(), roiLabelImage(r.rois, frame->depth.size()));
    const int column = o.column >= 0 ? o.column : frame->width() / 2;
    writeFileAtomically((fs::path(o.out) / "column_derivatives.csv").string(), columnDerivativesCsv(r.depth_m, column));
    writeFileAtomically((fs::path(o.out) / "rois.json").string(), doc.dump(2) + "\n");
  }
  if (o.json) {
    printJson(doc);
    return;
  }
  std::string stages;
  for (const RoiStage& st : kRoiStages) {
    char part[64];
    std::snprintf(part, sizeof part, "%s%s %.2f", stages.empty() ? "" : ", ", st.label, r.times.*st.ms);
    stages += part;
  }
  std::printf("%s: %d superpixels, %zu ROIs in %.2f ms (%s)\n", o.frame.c_str(), r.superpixels.count, r.rois.size(),
              r.times.total_ms, stages.c_str());
  std::printf("%s\n", describeProfile(profile).c_str());
  std::printf("%s\n", describeThresholds(r.thresholds, params).c_str());
  for (std::size_t i = 0; i < r.rois.size(); ++i) {
    const Roi& roi = r.rois[i];
    std::printf("roi %zu: bbox %d,%d %dx%d px, %d px, centre (%.3f, %.3f, %.3f) m, width %.3f m, height %.3f m\n",
                i + 1, roi.bbox.x, roi.bbox.y, roi.bbox.width, roi.bbox.height, roi.pixel_count, roi.centroid.x(),
                roi.centroid.y(), roi.centroid.z(), roi.width_m, roi.height_m);
  }
  if (!o.out.empty())
    std::printf("wrote the six figure panels, roi_labels.png, rois.json, column_derivatives.csv to %s\n",
                o.out.c_str());
}

}  // namespace

const CommandRegistration kSegmentCommand{
    {"segment", "Regions of interest from depth edges (paper section III)", kRoiFrameSource | kConfigDir | kJson,
     "print the ROIs as JSON"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<SegmentOptions>();
      cmd->add_option("FRAME", o->frame, "PCD file, PNG-pair or TUM folder, or ROS bag (first frame)")->required();
      cmd->add_option("--object", o->object, "expected object (configs/objects.yaml); default: any graspable size");
      cmd->add_option("--out", o->out, "write the figure's six images, rois.json, roi_labels.png here");
      cmd->add_option("--column", o->column, "image column for column_derivatives.csv (default: the middle)");
      cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd->callback([o] { runSegment(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
