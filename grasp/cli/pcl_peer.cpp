// The module vsgrasp_pcl_peer.so (see pcl_peer.h). Kept in its own translation unit: these PCL headers are the slowest
// to compile. The supervoxel and LCCP templates are precompiled for PointXYZRGBA in libpcl_segmentation (their impl/
// headers come in only with PCL_NO_PRECOMPILE).
#include "pcl_peer.h"

#include <pcl/features/integral_image_normal.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>

namespace vsgrasp::cli {

std::vector<pcl::PointIndices> pclPeerSegment(const Cloud::ConstPtr& cloud, const PclPeerParams& p) {
  auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  pcl::IntegralImageNormalEstimation<PointT, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(p.normal_max_depth_change);
  ne.setNormalSmoothingSize(p.normal_smoothing);
  ne.setInputCloud(cloud);
  ne.compute(*normals);

  pcl::OrganizedMultiPlaneSegmentation<PointT, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(p.plane_min_inliers);
  mps.setAngularThreshold(p.plane_angular_threshold_rad);
  mps.setDistanceThreshold(p.plane_distance_threshold_m);
  mps.setInputNormals(normals);
  mps.setInputCloud(cloud);
  std::vector<pcl::PlanarRegion<PointT>, Eigen::aligned_allocator<pcl::PlanarRegion<PointT>>> regions;
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers, boundary;
  auto labels = std::make_shared<pcl::PointCloud<pcl::Label>>();
  std::vector<pcl::PointIndices> label_indices;
  mps.segmentAndRefine(regions, coefficients, inliers, labels, label_indices, boundary);

  // PCL 1.13: the comparator joins only points whose label is in this set, so
  // pass every label that is not a large plane (see docs/platform notes).
  pcl::EuclideanClusterComparator<PointT, pcl::Label>::ExcludeLabelSetPtr not_planes =
      std::make_shared<std::set<std::uint32_t>>();
  std::set<std::uint32_t> plane_labels;
  for (std::size_t i = 0; i < label_indices.size(); ++i)
    if (label_indices[i].indices.size() > p.plane_min_inliers) plane_labels.insert(std::uint32_t(i));
  for (const auto& l : *labels)
    if (!plane_labels.count(l.label)) not_planes->insert(l.label);
  auto comparator = std::make_shared<pcl::EuclideanClusterComparator<PointT, pcl::Label>>();
  comparator->setInputCloud(cloud);
  comparator->setLabels(labels);
  comparator->setExcludeLabels(not_planes);
  comparator->setDistanceThreshold(p.cluster_distance_threshold_m, false);

  pcl::PointCloud<pcl::Label> cluster_labels;
  std::vector<pcl::PointIndices> clusters;
  pcl::OrganizedConnectedComponentSegmentation<PointT, pcl::Label> occs(comparator);
  occs.setInputCloud(cloud);
  occs.segment(cluster_labels, clusters);
  std::vector<pcl::PointIndices> out;
  for (auto& c : clusters)
    if (c.indices.size() >= p.min_cluster_size) out.push_back(std::move(c));
  return out;
}

static_assert(std::is_same_v<PointT, pcl::PointXYZRGBA>, "libpcl_segmentation precompiles LCCP for PointXYZRGBA only");

std::vector<pcl::PointIndices> lccpPeerSegment(const Cloud::ConstPtr& cloud, const LccpPeerParams& p) {
  pcl::SupervoxelClustering<PointT> super(p.voxel_resolution_m, p.seed_resolution_m);
  super.setUseSingleCameraTransform(p.use_single_camera_transform);
  super.setInputCloud(cloud);
  super.setColorImportance(p.color_importance);
  super.setSpatialImportance(p.spatial_importance);
  super.setNormalImportance(p.normal_importance);
  std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> supervoxels;
  super.extract(supervoxels);
  if (supervoxels.empty()) return {};
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  super.getSupervoxelAdjacency(adjacency);

  pcl::LCCPSegmentation<PointT> lccp;
  lccp.setConcavityToleranceThreshold(p.concavity_tolerance_deg);
  lccp.setSanityCheck(p.sanity_check);
  lccp.setSmoothnessCheck(true, p.voxel_resolution_m, p.seed_resolution_m, p.smoothness_threshold);
  lccp.setKFactor(p.k_factor);
  lccp.setInputSupervoxels(supervoxels, adjacency);
  lccp.setMinSegmentSize(p.min_segment_size_supervoxels);
  lccp.segment();

  const pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = super.getLabeledCloud();  // one point per input pixel
  lccp.relabelCloud(*labelled);
  std::map<std::uint32_t, pcl::PointIndices> segments;
  for (std::size_t i = 0; i < labelled->size(); ++i)
    if (const std::uint32_t l = (*labelled)[i].label; l != 0) segments[l].indices.push_back(int(i));
  std::vector<pcl::PointIndices> out;
  out.reserve(segments.size());
  for (auto& [label, s] : segments) out.push_back(std::move(s));
  return out;
}

namespace {
const PclPeerApi api{&pclPeerSegment, &lccpPeerSegment};
}  // namespace

}  // namespace vsgrasp::cli

extern "C" __attribute__((visibility("default"))) const void* vsgrasp_pcl_peer_api() { return &vsgrasp::cli::api; }
