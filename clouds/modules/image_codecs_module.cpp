// vsgrasp_image_codecs.so: OpenCV's image codecs, loaded on first image read/write.
#include <opencv2/imgcodecs.hpp>

#include "image_codecs_api.h"

namespace {

cv::Mat read(const std::string& path, int flags) { return cv::imread(path, flags); }
bool write(const std::string& path, const cv::Mat& image) { return cv::imwrite(path, image); }

cv::Mat decode(const cv::Mat& bytes, int flags) { return cv::imdecode(bytes, flags); }

const vsgrasp::ImageCodecsApi api{&read, &write, &decode};

}  // namespace

extern "C" __attribute__((visibility("default"))) const void* vsgrasp_image_codecs_api() { return &api; }
