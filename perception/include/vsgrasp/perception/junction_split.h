#pragma once
// Objects standing on or leaning against other objects (not in the paper).
//
// Where a can stands on a box, a box lies on a box or a bottle leans on a
// box, the crease between them is concave but often too weak or too short
// for the depth-edge filter to close, and both objects come out as one
// superpixel. Stein et al.'s local convexity ("Object Partitioning using
// Local Convexity", CVPR 2014; PCL's LCCPSegmentation on supervoxels) is
// applied inside each candidate superpixel, on a grid of surface patches
// instead of supervoxels (the cloud is organised, so the grid is free):
//
// 1. The image is tiled into square cells of patch_size_m x f / z px (z:
//    the candidates' median depth, where a patch is patch_size_m wide); each
//    cell's pixels of the superpixel at its centre give a patch: centroid x
//    and outward normal n (least-squares plane, oriented towards the camera).
// 2. Two 4-adjacent patches of one superpixel meet concavely when
//    (n1 - n2) . (x1 - x2) < 0 and their normals differ by more than
//      max(min_concave_angle, normal_noise_multiple x sigma_angle),
//    sigma_angle = 2 sqrt(12) sigma_z(z) / (s sqrt(N)): the noise of the angle
//    between two planes fitted to N points over a patch s metres wide, with
//    per-point depth noise sigma_z(z) (the frame's, growing as z^2).
// 3. Patches with a concave connection form the junction band; the other
//    patches, connected through non-concave connections, are the parts (a
//    one-patch gap in the band does not join them). Band patches join the
//    part they reach through a non-concave connection (breadth first).
// 4. Two parts stay apart only where at least min_concave_fraction of the
//    connections along their common boundary are concave (else they are one
//    surface the band cut by noise); a part is an object when it has at
//    least min_pixels pixels and at most max_internal_concave_fraction of
//    the connections between its own patches are concave. A superpixel is
//    split when it holds two objects or more and at most max_band_fraction
//    of its patches are in the band (more: a concave surface, a bowl's
//    inside, which noise would shatter). The largest object keeps the
//    label, each other one becomes a superpixel of its own, and the rest
//    stays with the superpixel; pixels of cells without a patch of their
//    superpixel take the part of the nearest patch (in 3D) among the
//    adjacent cells.
//
// Convex creases (a bottle's shoulder, a box's edges) and flat ones never
// split; part merging later judges the new boundaries again.
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/param_range.h"
#include "vsgrasp/perception/superpixels.h"

namespace vsgrasp {

struct JunctionSplitParams {
  bool enabled = true;
  double patch_size_m = 0.02;             // patch width at the candidates' median depth
  double min_concave_angle_rad = 0.1745;  // 10 deg, LCCP's concavity tolerance
  double normal_noise_multiple = 2.0;     // x sigma_angle
  double min_concave_fraction = 0.5;      // of the boundary between two parts
  double max_internal_concave_fraction =
      0.2;                          // of a part's own connections, for it to be an object (not a concave surface)
  double max_band_fraction = 0.35;  // of a superpixel's patches, for it to be split (more: a concave surface)
  int min_pixels = 300;             // smallest part (the size filter's min_pixels)
  void validate() const;
  // The ranges validate() and the loader (perception.yaml roi.junction_split)
  // check; the angle is written in degrees there.
  static constexpr ParamRange kPatchSizeM{0.002, 0.2}, kMinConcaveAngleDeg{0, 89}, kNormalNoiseMultiple{0, 100},
      kMinConcaveFraction{0.01, 1}, kMaxInternalConcaveFraction{0, 1}, kMaxBandFraction{0, 1};
};

struct JunctionSplitReport {
  int patches = 0;            // patches of the candidate superpixels
  int concave_links = 0;      // concave connections between them
  int split_superpixels = 0;  // superpixels cut
  int new_superpixels = 0;    // superpixels added
};

// Splits, in place, the superpixels of 2 x params.min_pixels to
// max_candidate_pixels pixels (larger ones are background). focal_px: the
// camera's focal length; sigma_z_mm_at_1m: the frame's white-equivalent depth
// noise at 1 m.
JunctionSplitReport splitJunctions(const Cloud& cloud, double focal_px, int max_candidate_pixels,
                                   double sigma_z_mm_at_1m, const JunctionSplitParams& params, Superpixels& sp);

}  // namespace vsgrasp
