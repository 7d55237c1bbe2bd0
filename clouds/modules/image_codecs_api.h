#pragma once
// The table vsgrasp_image_codecs.so (OpenCV's imgcodecs behind it) hands to
// image_io.cpp; see vsgrasp/clouds/module_loader.h for why it is a module.
#include <opencv2/core.hpp>

#include <string>

namespace vsgrasp {

struct ImageCodecsApi {
  cv::Mat (*read)(const std::string& path, int flags);           // cv::imread
  bool (*write)(const std::string& path, const cv::Mat& image);  // cv::imwrite
  cv::Mat (*decode)(const cv::Mat& bytes, int flags);            // cv::imdecode
};

inline constexpr const char* kImageCodecsModule = "vsgrasp_image_codecs.so";
inline constexpr const char* kImageCodecsEntry = "vsgrasp_image_codecs_api";

}  // namespace vsgrasp
