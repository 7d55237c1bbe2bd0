#include "vsgrasp/rosbag/frame_messages.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"

namespace vsgrasp {

namespace {

struct Field {
  std::uint32_t offset = 0;
  bool found = false;
};

// The float32 field `name` (colour: float32 or uint32, 4 bytes either way).
Field findField(const sensor_msgs::PointCloud2& m, const std::string& name, bool colour, const std::string& what) {
  for (const sensor_msgs::PointField& f : m.fields) {
    if (f.name != name) continue;
    const bool ok = f.count == 1 && (f.datatype == sensor_msgs::PointField::FLOAT32 ||
                                     (colour && f.datatype == sensor_msgs::PointField::UINT32));
    if (!ok)
      throw Error(what + ": field " + name + " has datatype " + std::to_string(int(f.datatype)) + " x " +
                  std::to_string(f.count) + " (expected one " + (colour ? "float32 or uint32" : "float32") + ")");
    if (std::size_t(f.offset) + 4 > m.point_step)
      throw Error(what + ": field " + name + " at byte " + std::to_string(f.offset) + " lies outside the " +
                  std::to_string(m.point_step) + "-byte point");
    return {f.offset, true};
  }
  return {};
}

std::string fieldNames(const sensor_msgs::PointCloud2& m) {
  std::string s;
  for (const auto& f : m.fields) s += (s.empty() ? "" : " ") + f.name;
  return s.empty() ? "none" : s;
}

void checkImage(const sensor_msgs::Image& m, int bytes_per_pixel, const std::string& what) {
  if (m.is_bigendian && bytes_per_pixel > 1) throw Error(what + ": big-endian image data is not supported");
  if (m.width == 0 || m.height == 0 || std::size_t(m.step) < std::size_t(m.width) * bytes_per_pixel ||
      m.data.size() < std::size_t(m.step) * m.height)
    throw Error(what + ": mismatched sizes: " + std::to_string(m.width) + " x " + std::to_string(m.height) + " " +
                m.encoding + ", step " + std::to_string(m.step) + ", but " + std::to_string(m.data.size()) +
                " bytes of data");
}

}  // namespace

PinholeIntrinsics toIntrinsics(const sensor_msgs::CameraInfo& m, const std::string& what) {
  PinholeIntrinsics k;
  k.width = int(m.width);
  k.height = int(m.height);
  k.fx = m.K[0];
  k.fy = m.K[4];
  k.cx = m.K[2];
  k.cy = m.K[5];
  k.distortion_model = m.distortion_model.empty() ? "none" : m.distortion_model;
  k.distortion = m.D;
  if (!(k.fx > 0.0) || !(k.fy > 0.0)) throw Error(what + ": K has no focal lengths (an uncalibrated camera)");
  return k;
}

// Organised PointCloud2 -> depth (z, NaN where a coordinate is missing) and
// BGR colour (packed rgb's low three bytes are B, G, R on little-endian
// data); `xyz` (CV_32FC3) too when given, for fitting intrinsics.
void checkIntrinsicsSize(const PinholeIntrinsics& k, const cv::Mat& image, const std::string& what,
                         const std::string& image_kind, const std::string& source) {
  if (k.width != image.cols || k.height != image.rows)
    throw Error(what + ": mismatched sizes: " + image_kind + " " + std::to_string(image.cols) + " x " +
                std::to_string(image.rows) + ", " + source + " " + std::to_string(k.width) + " x " +
                std::to_string(k.height));
}

void cloudToImages(const sensor_msgs::PointCloud2& m, const std::string& what, RgbdFrame& f, cv::Mat* xyz) {
  if (m.height <= 1)
    throw Error(what + ": unorganised cloud (" + std::to_string(m.width) + " x " + std::to_string(m.height) +
                "): vsgrasp needs an organised cloud (height > 1, one point per pixel), e.g. a driver's "
                "depth_registered/points");
  if (m.is_bigendian) throw Error(what + ": big-endian cloud data is not supported");
  const Field x = findField(m, "x", false, what), y = findField(m, "y", false, what),
              z = findField(m, "z", false, what);
  if (!x.found || !y.found || !z.found) throw Error(what + ": cloud lacks x, y or z (fields: " + fieldNames(m) + ")");
  Field c = findField(m, "rgb", true, what);
  if (!c.found) c = findField(m, "rgba", true, what);
  if (!c.found) throw Error(what + ": cloud has no rgb or rgba field (fields: " + fieldNames(m) + ")");
  const std::size_t w = m.width, h = m.height;
  if (std::size_t(m.row_step) < w * m.point_step || m.data.size() < std::size_t(m.row_step) * h)
    throw Error(what + ": mismatched sizes: " + std::to_string(w) + " x " + std::to_string(h) + " points of " +
                std::to_string(m.point_step) + " bytes, row_step " + std::to_string(m.row_step) + ", but " +
                std::to_string(m.data.size()) + " bytes of data");
  f.depth.create(int(h), int(w), CV_32FC1);
  f.color.create(int(h), int(w), CV_8UC3);
  if (xyz) xyz->create(int(h), int(w), CV_32FC3);
  for (std::size_t v = 0; v < h; ++v) {
    const std::uint8_t* row = m.data.data() + v * m.row_step;
    float* d = f.depth.ptr<float>(int(v));
    std::uint8_t* bgr = f.color.ptr<std::uint8_t>(int(v));
    cv::Point3f* p = xyz ? xyz->ptr<cv::Point3f>(int(v)) : nullptr;
    for (std::size_t u = 0; u < w; ++u, row += m.point_step) {
      float px, py, pz;
      std::memcpy(&px, row + x.offset, 4);
      std::memcpy(&py, row + y.offset, 4);
      std::memcpy(&pz, row + z.offset, 4);
      const bool valid = std::isfinite(px) && std::isfinite(py) && std::isfinite(pz) && pz > 0.f;
      d[u] = valid ? pz : NAN;
      std::memcpy(bgr + 3 * u, row + c.offset, 3);
      if (p) p[u] = valid ? cv::Point3f(px, py, pz) : cv::Point3f(NAN, NAN, NAN);
    }
  }
}

cv::Mat colourImage(const sensor_msgs::Image& m, const std::string& what) {
  if (m.encoding != "rgb8" && m.encoding != "bgr8")
    throw Error(what + ": colour encoding '" + m.encoding + "' is not supported (rgb8 or bgr8)");
  checkImage(m, 3, what);
  const cv::Mat in(int(m.height), int(m.width), CV_8UC3, const_cast<std::uint8_t*>(m.data.data()), m.step);
  cv::Mat out;
  if (m.encoding == "bgr8")
    in.copyTo(out);
  else
    cv::cvtColor(in, out, cv::COLOR_RGB2BGR);
  return out;
}

// 16UC1: millimetres (the OpenNI / RealSense drivers' raw depth); 32FC1:
// metres (REP 118). 0 and non-finite are missing (NaN).
cv::Mat depthImage(const sensor_msgs::Image& m, const std::string& what) {
  const bool mm = m.encoding == "16UC1" || m.encoding == "mono16";
  if (!mm && m.encoding != "32FC1")
    throw Error(what + ": depth encoding '" + m.encoding + "' is not supported (16UC1 in mm or 32FC1 in m)");
  checkImage(m, mm ? 2 : 4, what);
  // Rows copied out of the message: its step need not keep 16- or 32-bit values aligned.
  cv::Mat raw(int(m.height), int(m.width), mm ? CV_16UC1 : CV_32FC1);
  for (int v = 0; v < raw.rows; ++v)
    std::memcpy(raw.ptr(v), m.data.data() + std::size_t(v) * m.step, raw.cols * raw.elemSize());
  if (mm) return depthFromRaw16(raw, 1000.0);
  for (int v = 0; v < raw.rows; ++v) {
    float* d = raw.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u)
      if (!(std::isfinite(d[u]) && d[u] > 0.f)) d[u] = NAN;
  }
  return raw;
}

sensor_msgs::CameraInfo cameraInfoOf(const PinholeIntrinsics& k, const std_msgs::Header& header) {
  sensor_msgs::CameraInfo info;
  info.header = header;
  info.width = std::uint32_t(k.width);
  info.height = std::uint32_t(k.height);
  info.distortion_model = k.distortion_model;
  info.D = k.distortion;
  info.K = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0};
  return info;
}

void frameToCloud(const RgbdFrame& frame, const std::string& frame_id, sensor_msgs::PointCloud2& m) {
  if (m.fields.size() != 4 || m.point_step != 16) {
    auto field = [](const char* name, std::uint32_t offset) {
      sensor_msgs::PointField f;
      f.name = name;
      f.offset = offset;
      f.datatype = sensor_msgs::PointField::FLOAT32;
      f.count = 1;
      return f;
    };
    m.fields = {field("x", 0), field("y", 4), field("z", 8), field("rgb", 12)};
    m.point_step = 16;
    m.is_bigendian = false;
    m.is_dense = false;
  }
  const int width = frame.width(), height = frame.height();
  m.header.stamp = ros::Time(frame.stamp_s);
  m.header.frame_id = frame_id;
  m.width = std::uint32_t(width);
  m.height = std::uint32_t(height);
  m.row_step = m.point_step * m.width;
  m.data.resize(std::size_t(m.row_step) * m.height);
  const PinholeIntrinsics& k = frame.intrinsics;
  for (int v = 0; v < height; ++v) {
    const float* d = frame.depth.ptr<float>(v);
    const std::uint8_t* bgr = frame.color.ptr<std::uint8_t>(v);
    std::uint8_t* out = m.data.data() + std::size_t(v) * m.row_step;
    for (int u = 0; u < width; ++u, out += 16) {
      const float z = d[u];
      const Eigen::Vector3f p = std::isfinite(z) && z > 0.f ? Eigen::Vector3f(k.backproject(u, v, z).cast<float>())
                                                            : Eigen::Vector3f::Constant(NAN);
      std::memcpy(out, p.data(), 12);
      const std::uint8_t rgb[4] = {bgr[3 * u], bgr[3 * u + 1], bgr[3 * u + 2], 0};  // 0x00RRGGBB, little-endian
      std::memcpy(out + 12, rgb, 4);
    }
  }
}

void frameToImages(const RgbdFrame& frame, const std::string& frame_id, sensor_msgs::Image& colour,
                   sensor_msgs::Image& depth) {
  auto fill = [&](sensor_msgs::Image& m, const cv::Mat& img, const char* encoding) {
    m.header.stamp = ros::Time(frame.stamp_s);
    m.header.frame_id = frame_id;
    m.height = std::uint32_t(img.rows);
    m.width = std::uint32_t(img.cols);
    m.encoding = encoding;
    m.is_bigendian = false;
    m.step = std::uint32_t(img.cols * img.elemSize());
    m.data.resize(std::size_t(m.step) * m.height);
    for (int v = 0; v < img.rows; ++v) std::memcpy(m.data.data() + std::size_t(v) * m.step, img.ptr(v), m.step);
  };
  fill(colour, frame.color, "bgr8");
  fill(depth, frame.depth, "32FC1");
}

}  // namespace vsgrasp
