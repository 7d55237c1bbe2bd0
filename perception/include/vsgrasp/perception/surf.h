#pragma once
// SURF, Speeded-Up Robust Features (Bay, Ess, Tuytelaars, Van Gool, CVIU
// 110(3), 2008), written from the paper: Debian's OpenCV ships without the
// non-free xfeatures2d module. Usable wherever a cv::Feature2D is:
//   auto surf = vsgrasp::Surf::create(400);
//   surf->detectAndCompute(image, mask, keypoints, descriptors);
//
// OpenCV conventions: KeyPoint::size is the box-filter size L (scale
// s = 1.2 L / 9), KeyPoint::angle is in degrees in [0, 360) in image
// coordinates (y down), KeyPoint::class_id holds the sign of the Laplacian
// (+1 / -1), KeyPoint::octave the octave, KeyPoint::response the Hessian
// determinant. Descriptors are CV_32F rows of 64 (or 128, extended) floats of
// unit length; match them with cv::NORM_L2. The Hessian threshold is in the
// units of 8-bit intensities, as OpenCV's SURF (typical 100-800).
// Note: SURF may be patent-encumbered in some jurisdictions; SIFT, ORB and
// AKAZE (OpenCV, free) are drop-in alternatives through makeFeatureDetector().
//
// Upsampling (setUpsample): the image is first doubled by linear interpolation
// and searched from an octave below the first (Lowe 2004 §3.3 doubles the
// input before the first level; cv::SIFT's first octave -1), so structures too
// small for the 9x9 filter at the input's resolution become keypoints: the
// remedy for small images such as a distant object's ROI. Keypoints are still
// reported in the input image's pixels (x = (u - 0.5) / 2 for a doubled-image
// pixel u, cv::resize's pixel centres; size halved), the mask is the input's,
// and the Hessian threshold means the same (responses are mean-intensity
// differences, independent of the filter size). Descriptors are sampled on the
// doubled image: match them only against descriptors made the same way.
#include <opencv2/features2d.hpp>

namespace vsgrasp {

class Surf : public cv::Feature2D {
 public:
  // nOctaveLayers: layers searched for maxima per octave; each octave holds
  // nOctaveLayers + 2 filter sizes (the paper: 2 -> 9, 15, 21, 27).
  // upsample: see above; nOctaves octaves are searched from the input's
  // resolution up, plus octave -1 (KeyPoint::octave -1) when upsampling.
  static cv::Ptr<Surf> create(double hessianThreshold = 100, int nOctaves = 4, int nOctaveLayers = 2,
                              bool extended = false, bool upright = false, bool upsample = false);

  void detectAndCompute(cv::InputArray image, cv::InputArray mask, std::vector<cv::KeyPoint>& keypoints,
                        cv::OutputArray descriptors, bool useProvidedKeypoints = false) override;

  int descriptorSize() const override { return extended_ ? 128 : 64; }
  int descriptorType() const override { return CV_32F; }
  int defaultNorm() const override { return cv::NORM_L2; }
  cv::String getDefaultName() const override { return "vsgrasp.SURF"; }
  bool empty() const override { return false; }

  void setHessianThreshold(double t);
  double getHessianThreshold() const { return threshold_; }
  void setNOctaves(int n);
  int getNOctaves() const { return octaves_; }
  void setNOctaveLayers(int n);
  int getNOctaveLayers() const { return layers_; }
  void setExtended(bool e) { extended_ = e; }
  bool getExtended() const { return extended_; }
  void setUpright(bool u) { upright_ = u; }
  bool getUpright() const { return upright_; }
  void setUpsample(bool u) { upsample_ = u; }
  bool getUpsample() const { return upsample_; }

 private:
  Surf(double threshold, int octaves, int layers, bool extended, bool upright, bool upsample);
  double threshold_;
  int octaves_, layers_;
  bool extended_, upright_, upsample_;
};

// The building blocks, exposed for tests.
namespace surf {

// Integral image (CV_32SC1, (rows + 1) x (cols + 1)) of an 8-bit grey image:
// exact sums, 255 * 2^31 / 255 pixels fit in int32.
cv::Mat integralImage(const cv::Mat& grey8);
// Sum of the pixels in [x, x + w) x [y, y + h), clipped to the image.
int boxSum(const cv::Mat& integral, int x, int y, int w, int h);

struct HessianResponse {
  float dxx, dyy, dxy;  // box-filter second derivatives, each lobe normalised by its area
  float det() const { return dxx * dyy - 0.81f * dxy * dxy; }  // (0.9 dxy)^2
};
// Box-filter approximations of the Gaussian second derivatives at pixel
// (x, y) for filter size L (9, 15, 21, ...). The filter must fit the image.
HessianResponse hessian(const cv::Mat& integral, int x, int y, int L);

// Filter sizes of octave `o` (0-based): the paper's 9, 15, 21, 27 | 15, 27, 39, 51 | ...
std::vector<int> filterSizes(int octave, int sizes_per_octave);

}  // namespace surf

}  // namespace vsgrasp
