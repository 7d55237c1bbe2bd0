#include "vsgrasp/clouds/sensor_layouts.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"

namespace vsgrasp {

const std::vector<PointFieldLayout> kCloudFields = {
    {"x", 0, std::uint8_t(PointFieldType::Float32), 1},
    {"y", 4, std::uint8_t(PointFieldType::Float32), 1},
    {"z", 8, std::uint8_t(PointFieldType::Float32), 1},
    {"rgb", 12, std::uint8_t(PointFieldType::Float32), 1},
};

namespace {

struct Field {
  std::uint32_t offset = 0;
  bool found = false;
};

// The float32 field `name` (colour: float32 or uint32, 4 bytes either way).
Field findField(const PointCloudLayout& m, const std::string& name, bool colour, const std::string& what) {
  for (const PointFieldLayout& f : m.fields) {
    if (f.name != name) continue;
    const bool ok = f.count == 1 && (f.datatype == std::uint8_t(PointFieldType::Float32) ||
                                     (colour && f.datatype == std::uint8_t(PointFieldType::Uint32)));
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

std::string fieldNames(const PointCloudLayout& m) {
  std::string s;
  for (const auto& f : m.fields) s += (s.empty() ? "" : " ") + f.name;
  return s.empty() ? "none" : s;
}

void checkImage(const ImageLayout& m, int bytes_per_pixel, const std::string& what) {
  if (m.is_bigendian && bytes_per_pixel > 1) throw Error(what + ": big-endian image data is not supported");
  if (m.width == 0 || m.height == 0 || std::size_t(m.step) < std::size_t(m.width) * bytes_per_pixel ||
      m.data_size < std::size_t(m.step) * m.height)
    throw Error(what + ": mismatched sizes: " + std::to_string(m.width) + " x " + std::to_string(m.height) + " " +
                m.encoding + ", step " + std::to_string(m.step) + ", but " + std::to_string(m.data_size) +
                " bytes of data");
}

}  // namespace

std::string cameraInfoTopicBeside(const std::string& topic) {
  const auto slash = topic.rfind('/');
  return (slash == std::string::npos ? std::string() : topic.substr(0, slash)) + "/camera_info";
}

std::string absoluteTopic(const std::string& t) { return !t.empty() && t[0] != '/' ? "/" + t : t; }

TopicChoice chooseTopics(const std::string& path, const std::string& topic_spec,
                         const std::vector<std::string>& cloud_topics, const std::string& noun,
                         const std::string& topic_list) {
  std::vector<std::string> topics;
  std::stringstream ss(topic_spec);
  for (std::string t; std::getline(ss, t, ',');)
    if (!t.empty()) topics.push_back(absoluteTopic(t));
  if (topics.empty()) {  // the only PointCloud2 topic
    topics = cloud_topics;
    if (topics.size() != 1)
      throw Error(path + ": " + (topics.empty() ? "no PointCloud2 topic" : "several PointCloud2 topics") +
                  "; choose with --topic CLOUD or --topic COLOR,DEPTH[,CAMERA_INFO] (the " + noun + " has " +
                  topic_list + ")");
  }
  if (topics.size() > 3)
    throw Error(path + ": topic '" + topic_spec + "': expected CLOUD or COLOR,DEPTH[,CAMERA_INFO]");
  TopicChoice c;
  if (topics.size() == 1) {
    c.cloud = topics[0];
  } else {
    c.colour = topics[0];
    c.depth = topics[1];
    if (topics.size() == 3) c.camera_info = topics[2];
  }
  return c;
}

CameraInfoMatrices cameraInfoMatrices(const PinholeIntrinsics& k) {
  return {{k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1},
          {1, 0, 0, 0, 1, 0, 0, 0, 1},
          {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0}};
}

PinholeIntrinsics intrinsicsFromCameraInfo(std::uint32_t width, std::uint32_t height, const double* K,
                                           const std::string& distortion_model, const std::vector<double>& D,
                                           const std::string& what) {
  PinholeIntrinsics k;
  k.width = int(width);
  k.height = int(height);
  k.fx = K[0];
  k.fy = K[4];
  k.cx = K[2];
  k.cy = K[5];
  k.distortion_model = distortion_model.empty() ? "none" : distortion_model;
  k.distortion = D;
  if (!(k.fx > 0.0) || !(k.fy > 0.0)) throw Error(what + ": K has no focal lengths (an uncalibrated camera)");
  return k;
}

void checkIntrinsicsSize(const PinholeIntrinsics& k, const cv::Mat& image, const std::string& what,
                         const std::string& image_kind, const std::string& source) {
  if (k.width != image.cols || k.height != image.rows)
    throw Error(what + ": mismatched sizes: " + image_kind + " " + std::to_string(image.cols) + " x " +
                std::to_string(image.rows) + ", " + source + " " + std::to_string(k.width) + " x " +
                std::to_string(k.height));
}

// Packed rgb's low three bytes are B, G, R on little-endian data.
void cloudLayoutToImages(const PointCloudLayout& m, const std::string& what, RgbdFrame& f, cv::Mat* xyz) {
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
  if (std::size_t(m.row_step) < w * m.point_step || m.data_size < std::size_t(m.row_step) * h)
    throw Error(what + ": mismatched sizes: " + std::to_string(w) + " x " + std::to_string(h) + " points of " +
                std::to_string(m.point_step) + " bytes, row_step " + std::to_string(m.row_step) + ", but " +
                std::to_string(m.data_size) + " bytes of data");
  f.depth.create(int(h), int(w), CV_32FC1);
  f.color.create(int(h), int(w), CV_8UC3);
  if (xyz) xyz->create(int(h), int(w), CV_32FC3);
  for (std::size_t v = 0; v < h; ++v) {
    const std::uint8_t* row = m.data + v * m.row_step;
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

cv::Mat colourFromLayout(const ImageLayout& m, const std::string& what) {
  if (m.encoding != "rgb8" && m.encoding != "bgr8")
    throw Error(what + ": colour encoding '" + m.encoding + "' is not supported (rgb8 or bgr8)");
  checkImage(m, 3, what);
  const cv::Mat in(int(m.height), int(m.width), CV_8UC3, const_cast<std::uint8_t*>(m.data), m.step);
  cv::Mat out;
  if (m.encoding == "bgr8")
    in.copyTo(out);
  else
    cv::cvtColor(in, out, cv::COLOR_RGB2BGR);
  return out;
}

// 16UC1: millimetres (the OpenNI / RealSense drivers' raw depth); 32FC1:
// metres (REP 118). 0 and non-finite are missing (NaN).
cv::Mat depthFromLayout(const ImageLayout& m, const std::string& what) {
  const bool mm = m.encoding == "16UC1" || m.encoding == "mono16";
  if (!mm && m.encoding != "32FC1")
    throw Error(what + ": depth encoding '" + m.encoding + "' is not supported (16UC1 in mm or 32FC1 in m)");
  checkImage(m, mm ? 2 : 4, what);
  // Rows copied out of the message: its step need not keep 16- or 32-bit values aligned.
  cv::Mat raw(int(m.height), int(m.width), mm ? CV_16UC1 : CV_32FC1);
  for (int v = 0; v < raw.rows; ++v)
    std::memcpy(raw.ptr(v), m.data + std::size_t(v) * m.step, raw.cols * raw.elemSize());
  if (mm) return depthFromRaw16(raw, 1000.0);
  for (int v = 0; v < raw.rows; ++v) {
    float* d = raw.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u)
      if (!(std::isfinite(d[u]) && d[u] > 0.f)) d[u] = NAN;
  }
  return raw;
}

void frameToCloudData(const RgbdFrame& frame, std::vector<std::uint8_t>& data) {
  const int width = frame.width(), height = frame.height();
  const std::size_t row_step = std::size_t(kCloudPointStep) * std::size_t(width);
  data.resize(row_step * std::size_t(height));
  const PinholeIntrinsics& k = frame.intrinsics;
  for (int v = 0; v < height; ++v) {
    const float* d = frame.depth.ptr<float>(v);
    const std::uint8_t* bgr = frame.color.ptr<std::uint8_t>(v);
    std::uint8_t* out = data.data() + std::size_t(v) * row_step;
    for (int u = 0; u < width; ++u, out += kCloudPointStep) {
      const float z = d[u];
      const Eigen::Vector3f p = std::isfinite(z) && z > 0.f ? Eigen::Vector3f(k.backproject(u, v, z).cast<float>())
                                                            : Eigen::Vector3f::Constant(NAN);
      std::memcpy(out, p.data(), 12);
      const std::uint8_t rgb[4] = {bgr[3 * u], bgr[3 * u + 1], bgr[3 * u + 2], 0};  // 0x00RRGGBB, little-endian
      std::memcpy(out + 12, rgb, 4);
    }
  }
}

std::size_t nearestStamp(const std::vector<std::int64_t>& sorted_ns, std::int64_t t) {
  const auto it = std::lower_bound(sorted_ns.begin(), sorted_ns.end(), t);
  if (it == sorted_ns.end()) return sorted_ns.size() - 1;
  // Differences as doubles: stamps from a file can be anything, their difference overflow.
  if (it != sorted_ns.begin() && double(t) - double(*std::prev(it)) < double(*it) - double(t))
    return std::size_t(std::prev(it) - sorted_ns.begin());
  return std::size_t(it - sorted_ns.begin());
}

RgbdFrame pairedFrame(cv::Mat colour, cv::Mat depth, PinholeIntrinsics k, double stamp_s, const std::string& frame_id,
                      const std::string& what, const std::string& colour_topic, const std::string& info_topic) {
  if (colour.size() != depth.size())
    throw Error(what + ": mismatched sizes: depth " + std::to_string(depth.cols) + " x " + std::to_string(depth.rows) +
                ", colour (" + colour_topic + ") " + std::to_string(colour.cols) + " x " + std::to_string(colour.rows) +
                ": the depth must be registered to the colour image");
  if (k.width == 0 && k.height == 0)  // some drivers leave the size out
    k.width = depth.cols, k.height = depth.rows;
  checkIntrinsicsSize(k, depth, what, "depth", info_topic);
  RgbdFrame f;
  f.color = std::move(colour);
  f.depth = std::move(depth);
  f.intrinsics = std::move(k);
  f.stamp_s = stamp_s;
  if (!frame_id.empty()) f.frame_id = frame_id;
  return f;
}

StampPairing pairByStamp(const std::vector<std::int64_t>& colour_ns, const std::vector<std::int64_t>& depth_ns) {
  using Stamped = std::pair<std::int64_t, std::size_t>;  // stamp, index
  auto sorted = [](const std::vector<std::int64_t>& ns) {
    std::vector<Stamped> out;
    for (std::size_t i = 0; i < ns.size(); ++i) out.emplace_back(ns[i], i);
    std::stable_sort(out.begin(), out.end(), [](const Stamped& a, const Stamped& b) { return a.first < b.first; });
    return out;
  };
  const std::vector<Stamped> c = sorted(colour_ns), d = sorted(depth_ns);
  std::vector<double> steps;
  for (std::size_t i = 1; i < d.size(); ++i) steps.push_back((double(d[i].first) - double(d[i - 1].first)) * 1e-9);
  double period = 1.0 / 30.0;
  if (!steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + long(steps.size() / 2), steps.end());
    if (steps[steps.size() / 2] > 0) period = steps[steps.size() / 2];
  }
  StampPairing out;
  out.tolerance_s = period / 2;
  for (const Stamped& depth : d) {
    const auto it =
        std::lower_bound(c.begin(), c.end(), depth.first, [](const Stamped& s, std::int64_t t) { return s.first < t; });
    const Stamped* best = nullptr;
    double best_dt = out.tolerance_s;
    for (auto cand : {it, it == c.begin() ? c.end() : std::prev(it)}) {
      if (cand == c.end()) continue;
      const double dt = std::abs(double(cand->first) - double(depth.first)) * 1e-9;
      if (dt <= best_dt) best = &*cand, best_dt = dt;
    }
    if (best)
      out.pairs.emplace_back(best->second, depth.second);
    else
      ++out.unmatched_depth;
  }
  return out;
}

}  // namespace vsgrasp
