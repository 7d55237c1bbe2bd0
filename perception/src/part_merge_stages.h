#pragma once
// The stages of mergeParts (part_merge.h says what they decide and why):
// candidates, contacts between them, pairs of parts by contact length, the
// local convexity of a pair, the merge of pairs whose union fits the size
// bounds, and one cluster per merged group. Internal to vsgrasp_perception;
// declared here so that the tests can drive each stage on small inputs.
#include <pcl/PointIndices.h>

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/perception/cylinder_size_filter.h"
#include "vsgrasp/perception/depth_edges.h"
#include "vsgrasp/perception/part_merge.h"
#include "vsgrasp/perception/superpixels.h"

namespace vsgrasp::part_merge_stages {

// What the stages read of a frame, all w x h in pixel order: the organised
// cloud, its depth image (m) and the superpixel labels (0 = none).
struct PartImage {
  const Cloud& cloud;
  const float* Z;
  const int* L;
  int w, h;
};

// The superpixels of at most max_pixels pixels, numbered 0..m-1 by label.
struct Candidates {
  std::vector<int> index_of;              // per superpixel label: its candidate, -1 when none
  std::vector<int> label_of;              // per candidate: its superpixel label
  std::vector<pcl::PointIndices> points;  // per candidate: its pixels, in pixel order
};
Candidates selectCandidates(const Superpixels& sp, int max_pixels);

// Pixel i in one candidate facing pixel j = i + dir (dir 1: along the row,
// w: along the column) or j = i + band x dir across the contour band, in
// another candidate.
struct Contact {
  std::uint64_t key;  // lower candidate << 32 | higher candidate
  int i, j, dir;
  bool jump;  // a depth jump lies between i and j
};

// Every contact between two candidates, sorted by key. A contact across a
// depth jump is kept only with across_jumps and a gap of at most max_gap_m.
// band = 2 k1 + contour dilation: the width of the contour band.
void findContacts(const PartImage& im, const Candidates& cands, const DepthEdgeParams& edges, const PartMergeParams& p,
                  std::vector<Contact>& contacts);

// The outward (camera-facing) unit normal at pixel q from central
// differences over +-span px; false where a tap leaves superpixel `label`,
// the image or the valid depth.
bool outwardNormal(const PartImage& im, int q, int label, int span, Eigen::Vector3f& n);

// The pixels span + 1 px beyond each side of a contact (qi on i's side, qj
// on j's: inside each part when it is that wide); false off the image.
bool contactEnds(const PartImage& im, const Contact& ct, int span, int& qi, int& qj);
// The patch centres span + 1 px inside each part of a contact (qi on i's
// side, qj on j's) and their normals; false when either has none.
bool contactPatches(const PartImage& im, const Contact& ct, int span, int& qi, int& qj, Eigen::Vector3f& ni,
                    Eigen::Vector3f& nj);

// The depth profile between qi and qj (qj = qi + n dir) against the chord
// joining them (inverse depth is linear along the image of a 3D segment):
// +1 when it bulges towards the camera by more than tol_at_1m x z^2 (m, z
// the nearer end's depth) and nowhere sinks behind by more (a ridge), -1 when
// it sinks behind by more (a groove, or a step: in front, then behind), 0
// otherwise or when an end has no depth.
int chordProfileSign(const float* Z, int qi, int qj, int dir, float tol_at_1m);

// Local convexity of a pair of parts over its contacts [begin, end):
// at least min_convex_fraction of the judged ones convex, or fewer than 3
// judged (no evidence of a concave connection). sigma_z_m: the depth noise
// at 1 m.
bool isConvexConnection(const PartImage& im, const Candidates& cands, const Contact* begin, const Contact* end,
                        const PartMergeParams& p, float sigma_z_m);

// Pairs of candidates with at least min_contact_px contacts, by decreasing
// count; [begin, end) is their run in the sorted contacts.
struct ContactPair {
  int count, a, c;
  std::size_t begin, end;
};
std::vector<ContactPair> contactPairs(const std::vector<Contact>& contacts, int min_contact_px);

// The union-find forest after merging the pairs in order: a pair joins when
// it is not yet one group, the union has at most max_pixels pixels, (with
// require_convex) its connection is convex, and its measured width and height
// fit the bounds (a fragment under a tenth of the union joins unmeasured).
std::vector<int> mergeTouchingParts(const PartImage& im, const Candidates& cands, const std::vector<Contact>& contacts,
                                    const std::vector<ContactPair>& pairs, const PartMergeParams& p,
                                    const SizeBounds& bounds, const std::optional<Eigen::Vector3f>& up,
                                    double sigma_z_mm_at_1m);

// One cluster per root of `parent`, in order of the group's smallest
// candidate, with the pixels of its candidates (taken out of cands.points)
// in pixel order; groups (optional): the superpixel labels of each.
std::vector<pcl::PointIndices> clustersOfGroups(std::vector<int>& parent, Candidates& cands,
                                                std::vector<std::vector<int>>* groups);

}  // namespace vsgrasp::part_merge_stages
