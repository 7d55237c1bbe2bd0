#include "vsgrasp/clouds/image_io.h"

#include <opencv2/imgcodecs.hpp>  // flags only: the codecs are in a module
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "../modules/image_codecs_api.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/module_loader.h"

namespace fs = std::filesystem;

namespace vsgrasp {

namespace {

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

const ImageCodecsApi& codecs() { return moduleApi<ImageCodecsApi>(kImageCodecsModule, kImageCodecsEntry); }

}  // namespace

cv::Mat readImageFile(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(path + ": no such image file");
  cv::Mat img;
  try {
    img = codecs().read(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot decode image: " + e.what());
  }
  if (img.empty()) throw Error(path + ": cannot decode image (corrupt, truncated or not an image)");
  return img;
}

cv::Mat decodeImageBytes(const std::uint8_t* data, std::size_t size, const std::string& what) {
  if (size == 0 || size > std::size_t(INT32_MAX))
    throw Error(what + ": cannot decode image: " + std::to_string(size) + " bytes");
  const cv::Mat bytes(1, int(size), CV_8UC1, const_cast<std::uint8_t*>(data));
  cv::Mat img;
  try {
    img = codecs().decode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(what + ": cannot decode image: " + e.what());
  }
  if (img.empty()) throw Error(what + ": cannot decode image (corrupt, truncated or not an image)");
  return img;
}

PinholeIntrinsics readCameraInfo(const std::string& path) {
  ConfigNode root = ConfigNode::loadFile(path);
  PinholeIntrinsics k;
  k.width = root.integer("image_width", 1, 100000);
  k.height = root.integer("image_height", 1, 100000);
  const ConfigNode m = root.child("camera_matrix");
  if (m.integer("rows", 3, 3) != 3 || m.integer("cols", 3, 3) != 3) m.fail("rows", "must be 3x3");
  const std::vector<double> K = m.numbers("data", 9, 9, -1e7, 1e7);
  k.fx = K[0];
  k.cx = K[2];
  k.fy = K[4];
  k.cy = K[5];
  if (!(k.fx > 0) || !(k.fy > 0)) m.fail("data", "focal lengths (data[0], data[4]) must be positive");
  if (root.has("distortion_model"))
    k.distortion_model = root.choice("distortion_model", {"plumb_bob", "rational_polynomial", "equidistant", "none"});
  if (root.has("distortion_coefficients")) {
    const ConfigNode d = root.child("distortion_coefficients");
    d.allow("rows");
    d.allow("cols");
    k.distortion = d.numbers("data", 0, 14, -1e3, 1e3);
  }
  for (const char* optional :
       {"camera_name", "rectification_matrix", "projection_matrix", "binning_x", "binning_y", "roi"})
    root.allow(optional);
  root.rejectUnknownKeys();
  return k;
}

void writeCameraInfo(const std::string& path, const PinholeIntrinsics& k, const std::string& camera_name) {
  validateIntrinsics(k, path);
  std::ostringstream y;
  y << std::setprecision(17);
  y << "image_width: " << k.width << "\nimage_height: " << k.height << "\ncamera_name: " << camera_name
    << "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [" << k.fx << ", 0, " << k.cx << ", 0, " << k.fy << ", " << k.cy
    << ", 0, 0, 1]\n";
  y << "distortion_model: " << k.distortion_model
    << "\ndistortion_coefficients:\n  rows: 1\n  cols: " << k.distortion.size() << "\n  data: [";
  for (std::size_t i = 0; i < k.distortion.size(); ++i) y << (i ? ", " : "") << k.distortion[i];
  y << "]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n";
  y << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [" << k.fx << ", 0, " << k.cx << ", 0, 0, " << k.fy << ", "
    << k.cy << ", 0, 0, 0, 1, 0]\n";
  writeFileAtomically(path, y.str());
}

cv::Mat readDepthPng(const std::string& path, double units_per_m, cv::Size expected) {
  cv::Mat raw = readImageFile(path);
  if (raw.type() != CV_16UC1)
    throw Error(path + ": depth image must be single-channel 16-bit (got " + std::to_string(raw.channels()) +
                " channel(s) of " +
                (raw.depth() == CV_8U    ? "8"
                 : raw.depth() == CV_16U ? "16"
                                         : "other") +
                "-bit)");
  if (!expected.empty() && raw.size() != expected)
    throw Error(path + ": depth image is " + sizeText(raw.size()) + ", expected " + sizeText(expected));
  return depthFromRaw16(raw, units_per_m);
}

cv::Mat depthFromRaw16(const cv::Mat& raw, double units_per_m) {
  CV_Assert(raw.type() == CV_16UC1);
  cv::Mat depth(raw.size(), CV_32FC1);
  const float scale = float(1.0 / units_per_m);
  for (int v = 0; v < raw.rows; ++v) {
    const std::uint16_t* r = raw.ptr<std::uint16_t>(v);
    float* d = depth.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u) d[u] = r[u] ? float(r[u]) * scale : std::numeric_limits<float>::quiet_NaN();
  }
  return depth;
}

void writeDepthPng(const std::string& path, const cv::Mat& depth_m, double units_per_m) {
  if (depth_m.type() != CV_32FC1) throw Error(path + ": depth to write must be CV_32FC1 metres");
  cv::Mat raw(depth_m.size(), CV_16UC1);
  for (int v = 0; v < raw.rows; ++v) {
    const float* d = depth_m.ptr<float>(v);
    std::uint16_t* r = raw.ptr<std::uint16_t>(v);
    for (int u = 0; u < raw.cols; ++u) {
      const double units = std::isfinite(d[u]) ? std::round(d[u] * units_per_m) : 0.0;
      r[u] = (units > 0.0 && units <= 65535.0) ? std::uint16_t(units) : 0;
    }
  }
  writeImage(path, raw);
}

cv::Mat readColorImage(const std::string& path, cv::Size expected) {
  cv::Mat img = readImageFile(path);
  if (img.depth() != CV_8U) throw Error(path + ": colour image must be 8-bit per channel");
  if (!expected.empty() && img.size() != expected)
    throw Error(path + ": colour image is " + sizeText(img.size()) + ", expected " + sizeText(expected));
  cv::Mat bgr;
  if (img.channels() == 1)
    cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  else if (img.channels() == 4)
    cv::cvtColor(img, bgr, cv::COLOR_BGRA2BGR);
  else if (img.channels() == 3)
    bgr = img;
  else
    throw Error(path + ": colour image has " + std::to_string(img.channels()) + " channels");
  return bgr;
}

void writeImage(const std::string& path, const cv::Mat& image) {
  const ImageCodecsApi& c = codecs();  // before any temporary exists
  writeViaTemporary(path, [&](const std::string& tmp) {
    try {
      return c.write(tmp, image);  // the temporary keeps the extension: OpenCV picks the encoder from it
    } catch (const cv::Exception&) {
      return false;
    }
  });
}

bool isPngPairFolder(const std::string& dir) {
  std::error_code ec;
  const fs::path d(dir);
  return fs::is_directory(d, ec) && fs::is_regular_file(d / "depth.png", ec) &&
         fs::is_regular_file(d / "camera_info.yaml", ec);
}

RgbdFrame readPngPair(const std::string& dir) {
  const fs::path d(dir);
  RgbdFrame f;
  f.intrinsics = readCameraInfo((d / "camera_info.yaml").string());
  const cv::Size size(f.intrinsics.width, f.intrinsics.height);
  f.depth = readDepthPng((d / "depth.png").string(), 1000.0, size);
  std::error_code ec;
  if (fs::is_regular_file(d / "color.png", ec))
    f.color = readColorImage((d / "color.png").string(), size);
  else
    f.color = cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 0));
  return f;
}

void writePngPair(const std::string& dir, const RgbdFrame& frame) {
  validateFrame(frame, dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create folder: " + ec.message());
  const fs::path d(dir);
  writeImage((d / "color.png").string(), frame.color);
  writeDepthPng((d / "depth.png").string(), frame.depth, 1000.0);
  writeCameraInfo((d / "camera_info.yaml").string(), frame.intrinsics);
}

}  // namespace vsgrasp
