// The one translation unit that instantiates the PCL-style filters for the
// project's point type: PCL headers are slow to compile, so they are compiled
// here once (explicit instantiation) and nowhere else.
#include "vsgrasp/perception/roi_extractor.h"

#include <chrono>
#include <cmath>
#include <filesystem>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/perception/impl/cylinder_size_filter.hpp"
#include "vsgrasp/perception/impl/depth_edge_filter.hpp"

namespace vsgrasp {

template class DepthEdgeFilter<pcl::PointXYZRGBA>;
template class DepthEdgeFilter<pcl::PointXYZ>;
template class CylinderSizeFilter<pcl::PointXYZRGBA>;
template class CylinderSizeFilter<pcl::PointXYZ>;

const char* toString(RegionVerdict v) {
  switch (v) {
    case RegionVerdict::Accepted:
      return "accepted";
    case RegionVerdict::TooFewPixels:
      return "too_few_pixels";
    case RegionVerdict::TooManyPixels:
      return "too_many_pixels";
    case RegionVerdict::WrongWidth:
      return "wrong_width";
    case RegionVerdict::WrongHeight:
      return "wrong_height";
    case RegionVerdict::NoSupport:
      return "no_support";
    case RegionVerdict::BelowSupport:
      return "below_support";
  }
  return "?";
}

void RoiFilterParams::validate() const {
  const std::string what = "roi filter";
  auto fail = [&](const std::string& problem) { throw Error(what + ": " + problem); };
  requireInRange(what, "min_pixels", min_pixels, kPixels);
  requireInRange(what, "max_pixels", max_pixels, kPixels);
  if (max_pixels < min_pixels) fail("parameters min_pixels/max_pixels must satisfy min <= max");
  for (const auto& [name, v] : {std::pair<const char*, double>{"min_width_m", min_width_m},
                                {"max_width_m", max_width_m},
                                {"min_height_m", min_height_m},
                                {"max_height_m", max_height_m}})
    requireInRange(what, name, v, kSizeM);
  if (max_width_m < min_width_m) fail("parameters min_width_m/max_width_m must satisfy min <= max");
  if (max_height_m < min_height_m) fail("parameters min_height_m/max_height_m must satisfy min <= max");
  requireInRange(what, "width_tolerance", width_tolerance, kWidthTolerance);
  requireInRange(what, "min_visible_height", min_visible_height, kMinVisibleHeight);
  requireInRange(what, "height_tolerance", height_tolerance, kHeightTolerance);
}

// roi.depth_edges: the kernels, thresholds and masks of the depth-edge filter.
static DepthEdgeParams parseDepthEdgeSection(const ConfigNode& e) {
  DepthEdgeParams d;
  d.k1_px = e.integer("k1_px", 1, 50);
  d.k2_px = e.integer("k2_px", 1, 50);
  const std::string mode = e.choice("threshold_mode", {"fixed", "depth_scaled", "noise_scaled"});
  d.mode = mode == "fixed"          ? DepthEdgeParams::Mode::Fixed
           : mode == "depth_scaled" ? DepthEdgeParams::Mode::DepthScaled
                                    : DepthEdgeParams::Mode::NoiseScaled;
  d.jump_threshold_mm_px = e.number("jump_threshold_mm_per_px", 0.01, 1000.0);
  d.convex_threshold_mm_px2 = e.number("convex_threshold_mm_per_px2", 0.001, 100.0);
  d.concave_threshold_mm_px2 = e.number("concave_threshold_mm_per_px2", 0.001, 100.0);
  d.use_creases = e.flag("use_creases");
  auto odd = [&](const char* key) {
    const int v = e.integer(key, 1, 63);
    if (v % 2 == 0) e.fail(key, "must be odd (a centred square element), got " + std::to_string(v));
    return v;
  };
  d.jump_mask_margin_px = e.integer("jump_mask_margin_px", 0, 32);
  d.crease_erosion_px = odd("crease_erosion_px");
  d.contour_dilation_px = odd("contour_dilation_px");
  const ConfigNode n = e.child("noise");
  d.noise.jump_multiple = n.number("jump_multiple", 0.1, 1000.0);
  d.noise.convex_multiple = n.number("convex_multiple", 0.1, 1000.0);
  d.noise.concave_multiple = n.number("concave_multiple", 0.1, 1000.0);
  d.noise.max_surface_slant_rad = n.number("max_surface_slant_deg", 10.0, 85.0) * M_PI / 180.0;
  d.noise.min_cylinder_radius_m = n.number("min_cylinder_radius_m", 0.001, 1.0);
  d.noise.estimation.stride_px = n.integer("sample_stride_px", 1, 64);
  d.noise.estimation.min_samples = n.integer("min_samples", 10, 10000000);
  n.rejectUnknownKeys();
  e.rejectUnknownKeys();
  return d;
}

RoiParams parseRoiParams(const ConfigNode& roi) {
  RoiParams p;
  p.edges = parseDepthEdgeSection(roi.child("depth_edges"));

  const ConfigNode s = roi.child("superpixels");
  p.superpixels.connectivity = s.integer("connectivity", 4, 8);
  if (p.superpixels.connectivity != 4 && p.superpixels.connectivity != 8) s.fail("connectivity", "must be 4 or 8");
  p.superpixels.restore_band_px = s.integer("restore_band_px", 0, 32);
  s.rejectUnknownKeys();

  const ConfigNode sp = roi.child("support_plane");
  p.support.enabled = sp.flag("enabled");
  p.support.noise_multiple = sp.number("noise_multiple", SupportPlaneParams::kNoiseMultiple);
  p.support.min_distance_m = sp.number("min_distance_m", SupportPlaneParams::kMinDistanceM);
  p.support.min_inlier_fraction = sp.number("min_inlier_fraction", SupportPlaneParams::kMinInlierFraction);
  p.support.iterations = sp.integer("ransac_iterations", SupportPlaneParams::kIterations);
  sp.rejectUnknownKeys();

  const ConfigNode j = roi.child("junction_split");
  p.junction.enabled = j.flag("enabled");
  using Junction = JunctionSplitParams;
  p.junction.patch_size_m = j.number("patch_size_m", Junction::kPatchSizeM);
  p.junction.min_concave_angle_rad = j.number("min_concave_angle_deg", Junction::kMinConcaveAngleDeg) * M_PI / 180.0;
  p.junction.normal_noise_multiple = j.number("normal_noise_multiple", Junction::kNormalNoiseMultiple);
  p.junction.min_concave_fraction = j.number("min_concave_fraction", Junction::kMinConcaveFraction);
  p.junction.max_band_fraction = j.number("max_band_fraction", Junction::kMaxBandFraction);
  p.junction.max_internal_concave_fraction =
      j.number("max_internal_concave_fraction", Junction::kMaxInternalConcaveFraction);
  j.rejectUnknownKeys();

  const ConfigNode m = roi.child("part_merge");
  p.merge.enabled = m.flag("enabled");
  using Merge = PartMergeParams;
  p.merge.min_contact_px = m.integer("min_contact_px", Merge::kMinContactPx);
  p.merge.across_jumps = m.flag("across_jumps");
  p.merge.max_gap_m = m.number("max_gap_m", Merge::kMaxGapM);
  p.merge.require_convex = m.flag("require_convex");
  p.merge.flat_angle_rad = m.number("flat_angle_deg", Merge::kFlatAngleDeg) * M_PI / 180.0;
  p.merge.normal_span_px = m.integer("normal_span_px", Merge::kNormalSpanPx);
  p.merge.min_convex_fraction = m.number("min_convex_fraction", Merge::kMinConvexFraction);
  p.merge.chord_noise_multiple = m.number("chord_noise_multiple", Merge::kChordNoiseMultiple);
  m.rejectUnknownKeys();

  const ConfigNode f = roi.child("size_filter");
  p.filter.min_pixels = f.integer("min_pixels", RoiFilterParams::kPixels);
  p.filter.max_pixels = f.integer("max_pixels", RoiFilterParams::kPixels);
  if (p.filter.max_pixels < p.filter.min_pixels) f.fail("max_pixels", "must be >= min_pixels");
  const std::string axis = f.choice("axis", {"auto", "gravity", "pca"});
  p.filter.axis = axis == "auto"      ? RoiFilterParams::Axis::Auto
                  : axis == "gravity" ? RoiFilterParams::Axis::Gravity
                                      : RoiFilterParams::Axis::Pca;
  p.filter.min_width_m = f.number("min_width_m", RoiFilterParams::kSizeM);
  p.filter.max_width_m = f.number("max_width_m", RoiFilterParams::kSizeM);
  if (p.filter.max_width_m < p.filter.min_width_m) f.fail("max_width_m", "must be >= min_width_m");
  p.filter.min_height_m = f.number("min_height_m", RoiFilterParams::kSizeM);
  p.filter.max_height_m = f.number("max_height_m", RoiFilterParams::kSizeM);
  if (p.filter.max_height_m < p.filter.min_height_m) f.fail("max_height_m", "must be >= min_height_m");
  p.support.min_pixels = p.junction.min_pixels = p.filter.min_pixels;
  p.filter.width_tolerance = f.number("width_tolerance", RoiFilterParams::kWidthTolerance);
  p.filter.min_visible_height = f.number("min_visible_height", RoiFilterParams::kMinVisibleHeight);
  p.filter.height_tolerance = f.number("height_tolerance", RoiFilterParams::kHeightTolerance);
  f.rejectUnknownKeys();
  p.region_support.require_support = roi.flag("require_support");
  const ConfigNode rs = roi.child("region_support");
  using Support = RegionSupportParams;
  p.region_support.tolerance_m = rs.number("tolerance_m", Support::kToleranceM);
  p.region_support.noise_multiple = rs.number("noise_multiple", Support::kNoiseMultiple);
  p.region_support.max_plane_tilt_rad = rs.number("max_plane_tilt_deg", Support::kMaxPlaneTiltDeg) * M_PI / 180.0;
  p.region_support.probe_px = rs.integer("probe_px", Support::kProbePx);
  p.region_support.min_hidden_fraction = rs.number("min_hidden_fraction", Support::kMinHiddenFraction);
  p.region_support.max_flat_tilt_rad = rs.number("max_flat_tilt_deg", Support::kMaxFlatTiltDeg) * M_PI / 180.0;
  rs.rejectUnknownKeys();
  p.camera_profile = roi.text("camera_profile");
  roi.rejectUnknownKeys();
  return p;
}

void applyCameraProfile(RoiParams& p, const CameraProfile& profile) {
  p.camera_profile = profile.name;
  p.edges.noise.profile = profile.name;
  p.edges.noise.profile_sigma_z_mm = profile.depth_noise_mm_at_1m;
}

void applyCameraProfile(RoiParams& p, const std::string& perception_yaml, const std::string& profile) {
  const std::string profiles = (std::filesystem::path(perception_yaml).parent_path() / "camera_profiles.yaml").string();
  applyCameraProfile(p, loadCameraProfiles(profiles).find(profile.empty() ? p.camera_profile : profile));
}

RoiParams loadRoiParams(const std::string& path, const std::string& profile) {
  return loadRoiParams(ConfigNode::loadFile(path), profile);
}

RoiParams loadRoiParams(const ConfigNode& root, const std::string& profile) {
  RoiParams p = parseRoiParams(root.child("roi"));
  applyCameraProfile(p, root.file(), profile);
  for (const char* later : {"features", "matching", "database", "position_filter", "gripper"}) root.allow(later);
  root.rejectUnknownKeys();
  return p;
}

struct RoiExtractor::Workspace {
  DepthEdgeFilter<PointT> edges;
  Superpixels superpixels;
  CylinderSizeFilter<PointT> size;  // kept: PCL builds its index list once per cloud size
};

RoiExtractor::~RoiExtractor() = default;
RoiExtractor::RoiExtractor(RoiExtractor&&) noexcept = default;
RoiExtractor& RoiExtractor::operator=(RoiExtractor&&) noexcept = default;

RoiExtractor::RoiExtractor(const RoiParams& params) : params_(params), ws_(std::make_unique<Workspace>()) {
  ws_->edges.setParams(params_.edges);
  params_.edges.validate();
  params_.superpixels.validate();
  params_.support.validate();
  params_.junction.validate();
  params_.region_support.validate();
  params_.merge.validate();
  params_.filter.validate();
}

void RoiExtractor::setObject(const std::optional<ObjectSpec>& object) { object_ = object; }

SizeBounds RoiExtractor::bounds() const {
  const RoiFilterParams& f = params_.filter;
  SizeBounds b;
  b.min_pixels = f.min_pixels;
  b.max_pixels = f.max_pixels;
  if (object_) {
    b.min_width_m = object_->diameter_m * (1.0 - f.width_tolerance);
    b.max_width_m = object_->diameter_m * (1.0 + f.width_tolerance);
    b.min_height_m = object_->height_m * f.min_visible_height;
    b.max_height_m = object_->height_m * (1.0 + f.height_tolerance);
  } else {
    b.min_width_m = f.min_width_m;
    b.max_width_m = f.max_width_m;
    b.min_height_m = f.min_height_m;
    b.max_height_m = f.max_height_m;
  }
  return b;
}

RoiResult RoiExtractor::extract(const Cloud::ConstPtr& cloud, const std::optional<Eigen::Vector3f>& up_in,
                                double focal_px) const {
  requireOrganized(*cloud, "ROI extraction input");
  RoiResult r;
  const auto t0 = std::chrono::steady_clock::now();
  DepthEdgeFilter<PointT>& edges = ws_->edges;
  edges.setInputCloud(cloud);
  edges.setFocalLength(focal_px);
  edges.computeEdges();
  r.thresholds = edges.getThresholdReport();
  const DepthEdgeParams& ep = r.thresholds.resolved;  // this frame's thresholds
  r.edges = edges.getEdgeImages();
  r.depth_m = edges.getDepthImage();
  r.times.edges_ms = msSince(t0);

  const auto t1 = std::chrono::steady_clock::now();
  segmentSuperpixels(r.depth_m, r.edges, ep, params_.superpixels, ws_->superpixels);
  r.times.superpixels_ms = msSince(t1);
  const auto t1s = std::chrono::steady_clock::now();
  const SizeBounds size_bounds = bounds();
  const double sigma_z_mm = r.thresholds.sigma_d2_mm_px2 > 0.0
                                ? r.thresholds.sigma_d2_mm_px2 / secondDerivativeNoiseGain(ep.k1_px, ep.k2_px)
                                : params_.edges.noise.profile_sigma_z_mm;
  r.support =
      splitSupportPlanes(*cloud, r.depth_m, size_bounds.max_pixels, sigma_z_mm, ep, params_.support, ws_->superpixels);
  r.times.support_ms = msSince(t1s);
  const auto t1j = std::chrono::steady_clock::now();
  const double f_px = r.thresholds.focal_px > 0 ? r.thresholds.focal_px
                      : focal_px > 0            ? focal_px
                                                : DepthEdgeFilter<PointT>::estimateFocalLength(*cloud);
  r.junctions = splitJunctions(*cloud, f_px, size_bounds.max_pixels, sigma_z_mm, params_.junction, ws_->superpixels);
  r.superpixels = ws_->superpixels;
  r.times.junction_ms = msSince(t1j);

  std::optional<Eigen::Vector3f> up;
  if (params_.filter.axis != RoiFilterParams::Axis::Pca) up = up_in;
  if (params_.filter.axis == RoiFilterParams::Axis::Gravity && !up)
    throw Error("roi filter: axis 'gravity' needs the camera pose, and this frame has none (use 'auto' or 'pca')");
  const auto t2 = std::chrono::steady_clock::now();
  r.clusters = mergeParts(*cloud, r.depth_m, r.superpixels, ep, params_.merge, size_bounds, up, sigma_z_mm, &r.groups);
  r.times.merge_ms = msSince(t2);

  const auto t3 = std::chrono::steady_clock::now();
  CylinderSizeFilter<PointT>& size = ws_->size;
  size.setInputCloud(cloud);
  size.setClusters(r.clusters);
  size.setBounds(size_bounds);
  size.setUpVector(up);
  size.filter(r.rois);
  r.verdicts = size.getVerdicts();
  r.shapes = size.getShapes();
  r.times.filter_ms = msSince(t3);
  const auto t4 = std::chrono::steady_clock::now();
  r.region_support = checkRegionSupport(*cloud, r.clusters, r.support.found, up_in, sigma_z_mm, ep,
                                        params_.region_support, r.rois, r.verdicts, r.unsupported);
  r.times.region_support_ms = msSince(t4);
  r.times.total_ms = msSince(t0);
  return r;
}

std::optional<Eigen::Vector3f> upInCamera(const RgbdFrame& frame) {
  if (!frame.pose_known) return std::nullopt;
  return (frame.T_base_camera.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
}

RoiResult RoiExtractor::extract(const RgbdFrame& frame) const {
  return extract(frameToCloud(frame), upInCamera(frame), frame.intrinsics.fx);
}

}  // namespace vsgrasp
