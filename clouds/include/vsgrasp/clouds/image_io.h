#pragma once
// Colour + 16-bit depth PNG pairs with a ROS camera_info YAML
// (camera_calibration_parsers format: image_width, image_height,
// camera_matrix, distortion_model, distortion_coefficients, ...).
#include <cstddef>
#include <cstdint>
#include <string>

#include "vsgrasp/clouds/rgbd_frame.h"

namespace vsgrasp {

PinholeIntrinsics readCameraInfo(const std::string& path);
void writeCameraInfo(const std::string& path, const PinholeIntrinsics& k,
                     const std::string& camera_name = "vsgrasp_camera");

// Any image file as stored (cv::IMREAD_UNCHANGED); throws vsgrasp::Error naming
// the file when it is missing or cannot be decoded.
cv::Mat readImageFile(const std::string& path);
// An encoded image in memory (PNG, JPEG, ...) as stored (cv::IMREAD_UNCHANGED);
// throws vsgrasp::Error naming `what` when it cannot be decoded.
cv::Mat decodeImageBytes(const std::uint8_t* data, std::size_t size, const std::string& what);

// 16-bit depth PNG -> CV_32FC1 metres (0 -> NaN). `units_per_m`: 1000 for mm
// (ROS 16UC1), 5000 for TUM RGB-D. Throws vsgrasp::Error naming the file when
// it is unreadable, not single-channel 16-bit, or not `expected` in size (when
// expected is non-empty).
cv::Mat readDepthPng(const std::string& path, double units_per_m, cv::Size expected = {});
// CV_16UC1 raw depth in 1/units_per_m metres -> CV_32FC1 metres (0 -> NaN): the
// conversion of every 16-bit depth source (PNG files, ROS 16UC1 images).
cv::Mat depthFromRaw16(const cv::Mat& raw, double units_per_m);
// Writes CV_32FC1 metres as 16-bit PNG (NaN/out-of-range -> 0), atomically.
void writeDepthPng(const std::string& path, const cv::Mat& depth_m, double units_per_m);

// 8-bit colour image (grey or BGR(A) accepted) -> CV_8UC3 BGR.
cv::Mat readColorImage(const std::string& path, cv::Size expected = {});
// Writes any image with cv::imwrite atomically; throws vsgrasp::Error.
void writeImage(const std::string& path, const cv::Mat& image);

// A "PNG pair" folder: color.png, depth.png (16-bit, mm), camera_info.yaml.
bool isPngPairFolder(const std::string& dir);
RgbdFrame readPngPair(const std::string& dir);
void writePngPair(const std::string& dir, const RgbdFrame& frame);

}  // namespace vsgrasp
