#pragma once
// A textured grey test image: random blobs and bars, smoothed. Made in the
// tests so that they never depend on outside data.
#include <opencv2/imgproc.hpp>

namespace vsgrasp::test {

inline cv::Mat texture(int w = 480, int h = 360, unsigned seed = 7, int shapes = 260, int max_radius = 22) {
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(128));
  cv::RNG rng(seed);
  for (int i = 0; i < shapes; ++i) {
    const cv::Point c(rng.uniform(0, w), rng.uniform(0, h));
    const int r = rng.uniform(3, max_radius), g = rng.uniform(0, 256);
    if (i % 3)
      cv::circle(img, c, r, cv::Scalar(g), cv::FILLED, cv::LINE_AA);
    else
      cv::rectangle(img, cv::Rect(c.x, c.y, r, rng.uniform(3, max_radius + 8)), cv::Scalar(g), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.2);
  return img;
}

}  // namespace vsgrasp::test
