#include "vsgrasp/rosbag2/rosbag2_frame_source.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "recording.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/intrinsics_fit.h"
#include "vsgrasp/clouds/sensor_layouts.h"
#include "vsgrasp/rosbag2/ros2_messages.h"

namespace fs = std::filesystem;

namespace vsgrasp {

namespace {

using rosbag2::MessageBytes;
using rosbag2::RecordedTopic;
using rosbag2::Recording;
using rosbag2::StoredMessage;

std::string stampText(const ros2::Time& t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%d.%09u", t.sec, t.nanosec);
  return buf;
}

PointCloudLayout layoutOf(const ros2::PointCloud2& m) {
  PointCloudLayout l;
  l.height = m.height, l.width = m.width;
  for (const ros2::PointField& f : m.fields) l.fields.push_back({f.name, f.offset, f.datatype, f.count});
  l.is_bigendian = m.is_bigendian;
  l.point_step = m.point_step, l.row_step = m.row_step;
  l.data = m.data, l.data_size = m.data_size;
  return l;
}

ImageLayout layoutOf(const ros2::Image& m) {
  return {m.height, m.width, m.encoding, m.is_bigendian != 0, m.step, m.data, m.data_size};
}

// A CompressedImage's colour (jpeg or png, "bgr8; jpeg compressed bgr8" etc.) as BGR.
cv::Mat compressedColour(const ros2::CompressedImage& m, const std::string& what) {
  if (m.format.find("compressedDepth") != std::string::npos)
    throw Error(what + ": a compressedDepth image on the colour topic (format '" + m.format + "')");
  const cv::Mat img = decodeImageBytes(m.data, m.data_size, what);
  cv::Mat bgr;
  if (img.depth() != CV_8U) throw Error(what + ": colour image of more than 8 bits (format '" + m.format + "')");
  if (img.channels() == 3)
    bgr = img;
  else if (img.channels() == 4)
    cv::cvtColor(img, bgr, cv::COLOR_BGRA2BGR);
  else
    cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  // OpenCV decodes to BGR; a "rgb8; ..." format names the raw image's order before
  // compression, which the codec already undid: nothing to swap.
  return bgr;
}

// image_transport's compressedDepth: a 12-byte header (int32 format, float
// depthQuantA, depthQuantB) then a PNG. 16UC1: the PNG holds millimetres;
// 32FC1: inverse depth, z = A / (v - B), v = 0 missing.
cv::Mat compressedDepth(const ros2::CompressedImage& m, const std::string& what) {
  const std::string& f = m.format;
  if (f.find("compressedDepth") == std::string::npos)
    throw Error(what + ": depth as CompressedImage must be compressedDepth (format '" + f + "')");
  if (f.find("rvl") != std::string::npos)
    throw Error(what +
                ": compressedDepth rvl is not supported (png is: `compressed_depth_image_transport` "
                "parameter format png)");
  if (m.data_size < 12) throw Error(what + ": compressedDepth of " + std::to_string(m.data_size) + " bytes");
  float quant[2];
  std::memcpy(quant, m.data + 4, 8);
  const cv::Mat png = decodeImageBytes(m.data + 12, m.data_size - 12, what);
  if (png.type() != CV_16UC1) throw Error(what + ": compressedDepth's PNG is not 16-bit single-channel");
  const bool metres = f.rfind("32FC1", 0) == 0;
  if (!metres && f.rfind("16UC1", 0) != 0 && f.rfind("mono16", 0) != 0)
    throw Error(what + ": compressedDepth format '" + f + "' (expected 16UC1 or 32FC1)");
  if (!metres) return depthFromRaw16(png, 1000.0);
  cv::Mat depth(png.size(), CV_32FC1);
  for (int v = 0; v < png.rows; ++v)
    for (int u = 0; u < png.cols; ++u) {
      const float q = float(png.at<std::uint16_t>(v, u));
      const float z = q == 0.f ? NAN : quant[0] / (q - quant[1]);
      depth.at<float>(v, u) = std::isfinite(z) && z > 0.f ? z : NAN;
    }
  return depth;
}

// A message's header stamp from its first bytes (encapsulation, then
// builtin_interfaces/Time): pairing reads no pixels.
ros2::Time stampOf(const MessageBytes& b, const std::string& what) {
  if (b.size < 12) throw Error(what + ": a message of " + std::to_string(b.size) + " bytes has no header stamp");
  ros2::Time t;
  std::uint32_t sec, nsec;
  std::memcpy(&sec, b.data + 4, 4);
  std::memcpy(&nsec, b.data + 8, 4);
  if (b.data[1] == 0) sec = __builtin_bswap32(sec), nsec = __builtin_bswap32(nsec);  // big-endian CDR
  t.sec = std::int32_t(sec), t.nanosec = nsec;
  return t;
}

}  // namespace

struct Rosbag2FrameSource::Impl {
  std::unique_ptr<Recording> rec;
  bool clouds = true;
  std::string cloud_topic, color_topic, depth_topic, info_topic;
  bool color_compressed = false, depth_compressed = false;
  std::vector<std::int64_t> info_ns;  // sorted
  std::vector<PinholeIntrinsics> infos;
  std::string intrinsics_origin;
  std::vector<std::string> unchecked;  // topics read by type name: the file stores no definition
  std::optional<PinholeIntrinsics> fitted;
  std::vector<StoredMessage> cloud_msgs, color_msgs, depth_msgs;
  StampPairing pairing;
  std::size_t next = 0;

  std::string at(const std::string& topic) const { return rec->path() + ": topic " + topic; }

  std::string topicList() const {
    std::string s;
    for (const auto& [t, info] : rec->topics()) s += (s.empty() ? "" : ", ") + t + " (" + info.type + ")";
    return s.empty() ? "none: the recording holds no topics" : s;
  }

  // The topic exists, holds one of `types`, is CDR, and its stored definition
  // is the layout we decode. Returns its type.
  std::string requireTopic(const std::string& topic, std::initializer_list<const char*> types) {
    const auto t = rec->topics().find(topic);
    if (t == rec->topics().end()) throw Error(at(topic) + ": no such topic; the recording has " + topicList());
    const RecordedTopic& info = t->second;
    if (std::none_of(types.begin(), types.end(), [&](const char* ty) { return info.type == ty; })) {
      std::string expected;
      for (const char* ty : types) expected += (expected.empty() ? "" : " or ") + std::string(ty);
      throw Error(at(topic) + ": holds " + info.type + ", expected " + expected);
    }
    if (info.serialization_format != "cdr")
      throw Error(at(topic) + ": serialised as '" + info.serialization_format +
                  "', not cdr (ROS 2's rmw serialisation): vsgrasp decodes CDR only");
    if (!ros2::checkDefinition(info.type, info.definition_encoding, info.definition, info.where + ": topic " + topic))
      unchecked.push_back(topic);
    return info.type;
  }

  void readInfos(const std::string& topic) {
    std::vector<std::pair<std::int64_t, PinholeIntrinsics>> stamped;
    for (const StoredMessage& m : rec->messages(topic)) {
      const MessageBytes b = rec->read(m);
      const std::string what = rec->fileOf(m) + ": topic " + topic;
      const ros2::CameraInfo ci = ros2::decodeCameraInfo(b.data, b.size, what);
      stamped.emplace_back(ci.header.stamp.nanoseconds(),
                           intrinsicsFromCameraInfo(ci.width, ci.height, ci.k.data(), ci.distortion_model, ci.d,
                                                    what + " at " + stampText(ci.header.stamp)));
    }
    std::stable_sort(stamped.begin(), stamped.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [ns, k] : stamped) info_ns.push_back(ns), infos.push_back(std::move(k));
  }

  void openClouds(const std::string& topic) {
    cloud_topic = topic;
    requireTopic(topic, {ros2::kPointCloud2});
    const std::string info = cameraInfoTopicBeside(topic);
    if (const auto t = rec->topics().find(info); t != rec->topics().end() && t->second.type == ros2::kCameraInfo) {
      requireTopic(info, {ros2::kCameraInfo});
      readInfos(info);
      if (!infos.empty()) info_topic = info;
    }
    intrinsics_origin = info_topic.empty() ? "estimated from the first cloud's XYZ grid" : "from " + info_topic;
    cloud_msgs = rec->messages(topic);
  }

  std::vector<std::int64_t> stamps(const std::string& topic, const std::vector<StoredMessage>& msgs) {
    std::vector<std::int64_t> out;
    for (const StoredMessage& m : msgs)
      out.push_back(stampOf(rec->readPrefix(m, 64), rec->fileOf(m) + ": topic " + topic).nanoseconds());
    return out;
  }

  void openImages(const std::string& color, const std::string& depth, const std::string& info) {
    clouds = false;
    color_topic = color, depth_topic = depth;
    color_compressed = requireTopic(color, {ros2::kImage, ros2::kCompressedImage}) == ros2::kCompressedImage;
    depth_compressed = requireTopic(depth, {ros2::kImage, ros2::kCompressedImage}) == ros2::kCompressedImage;
    info_topic = info;
    for (const std::string& t : {cameraInfoTopicBeside(depth), cameraInfoTopicBeside(color)})
      if (info_topic.empty() && rec->topics().count(t)) info_topic = t;
    if (info_topic.empty())
      throw Error(rec->path() + ": topics " + color + "," + depth + ": no CameraInfo at " +
                  cameraInfoTopicBeside(depth) + " or " + cameraInfoTopicBeside(color) +
                  "; name it as a third topic (the recording has " + topicList() + ")");
    requireTopic(info_topic, {ros2::kCameraInfo});
    readInfos(info_topic);
    if (infos.empty()) throw Error(at(info_topic) + ": holds no messages");
    intrinsics_origin = "from " + info_topic;
    color_msgs = rec->messages(color);
    depth_msgs = rec->messages(depth);
    pairing = pairByStamp(stamps(color, color_msgs), stamps(depth, depth_msgs));
  }

  std::optional<RgbdFrame> nextCloud() {
    if (next >= cloud_msgs.size()) return std::nullopt;
    const StoredMessage& sm = cloud_msgs[next];
    const MessageBytes b = rec->read(sm);
    const std::string what_topic = rec->fileOf(sm) + ": topic " + cloud_topic;
    const ros2::PointCloud2 m = ros2::decodePointCloud2(b.data, b.size, what_topic);
    const std::string what = what_topic + " at " + stampText(m.header.stamp);
    RgbdFrame f;
    cv::Mat xyz;
    const bool fit = info_topic.empty() && !fitted;
    cloudLayoutToImages(layoutOf(m), what, f, fit ? &xyz : nullptr);
    if (fit) fitted = estimateIntrinsics(xyz, what).intrinsics;
    f.intrinsics = info_topic.empty() ? *fitted : infos[nearestStamp(info_ns, m.header.stamp.nanoseconds())];
    checkIntrinsicsSize(f.intrinsics, f.depth, what, "cloud", info_topic.empty() ? "the first cloud" : info_topic);
    f.stamp_s = m.header.stamp.seconds();
    if (!m.header.frame_id.empty()) f.frame_id = m.header.frame_id;
    ++next;
    return f;
  }

  // One image of a pair: its pixels and header.
  cv::Mat image(const StoredMessage& sm, const std::string& topic, bool compressed, bool depth, ros2::Header& h) {
    const MessageBytes b = rec->read(sm);
    const std::string what = rec->fileOf(sm) + ": topic " + topic;
    if (compressed) {
      const ros2::CompressedImage m = ros2::decodeCompressedImage(b.data, b.size, what);
      h = m.header;
      const std::string at_stamp = what + " at " + stampText(h.stamp);
      return depth ? compressedDepth(m, at_stamp) : compressedColour(m, at_stamp);
    }
    const ros2::Image m = ros2::decodeImage(b.data, b.size, what);
    h = m.header;
    const std::string at_stamp = what + " at " + stampText(h.stamp);
    return depth ? depthFromLayout(layoutOf(m), at_stamp) : colourFromLayout(layoutOf(m), at_stamp);
  }

  std::optional<RgbdFrame> nextPair() {
    if (next >= pairing.pairs.size()) return std::nullopt;
    const auto [ci, di] = pairing.pairs[next];
    ros2::Header dh, ch;
    cv::Mat depth = image(depth_msgs[di], depth_topic, depth_compressed, true, dh);
    cv::Mat colour = image(color_msgs[ci], color_topic, color_compressed, false, ch);
    RgbdFrame f = pairedFrame(std::move(colour), std::move(depth), infos[nearestStamp(info_ns, dh.stamp.nanoseconds())],
                              dh.stamp.seconds(), dh.frame_id, at(depth_topic) + " at " + stampText(dh.stamp),
                              color_topic, info_topic);
    ++next;
    return f;
  }
};

Rosbag2FrameSource::Rosbag2FrameSource(const std::string& path, const std::string& topic_spec)
    : impl_(std::make_unique<Impl>()) {
  Impl& b = *impl_;
  b.rec = std::make_unique<Recording>(path);
  std::vector<std::string> clouds;
  for (const auto& [t, info] : b.rec->topics())
    if (info.type == ros2::kPointCloud2) clouds.push_back(t);
  const TopicChoice c = chooseTopics(path, topic_spec, clouds, "recording", b.topicList());
  if (!c.cloud.empty())
    b.openClouds(c.cloud);
  else
    b.openImages(c.colour, c.depth, c.camera_info);
}

Rosbag2FrameSource::~Rosbag2FrameSource() = default;

std::optional<RgbdFrame> Rosbag2FrameSource::next() { return impl_->clouds ? impl_->nextCloud() : impl_->nextPair(); }

long Rosbag2FrameSource::size() const {
  return impl_->clouds ? long(impl_->cloud_msgs.size()) : long(impl_->pairing.pairs.size());
}

std::string Rosbag2FrameSource::describe() const {
  const Impl& b = *impl_;
  std::ostringstream s;
  s << b.rec->kind();
  if (b.clouds) {
    s << ", PointCloud2 " << b.cloud_topic;
  } else {
    s << ", " << (b.color_compressed ? "CompressedImage " : "Image ") << b.color_topic << " + "
      << (b.depth_compressed ? "CompressedImage " : "Image ") << b.depth_topic << " (matched by stamp within "
      << 1000.0 * b.pairing.tolerance_s << " ms";
    if (b.pairing.unmatched_depth) s << "; " << b.pairing.unmatched_depth << " depth images without colour skipped";
    s << ")";
  }
  s << ", intrinsics " << b.intrinsics_origin;
  if (!b.unchecked.empty()) {
    s << "; read by type name, the file stores no message definition for";
    for (const std::string& t : b.unchecked) s << " " << t;
  }
  return s.str();
}

namespace {
std::vector<Rosbag2TopicSummary> summaries(const Recording& rec) {
  std::vector<Rosbag2TopicSummary> out;
  for (const auto& [name, t] : rec.topics())
    out.push_back({name, t.type, t.serialization_format, t.message_count, ros2::isDecodedType(t.type)});
  return out;
}
}  // namespace

std::vector<Rosbag2TopicSummary> Rosbag2FrameSource::topics() const { return summaries(*impl_->rec); }

std::vector<Rosbag2TopicSummary> rosbag2Topics(const std::string& path) { return summaries(Recording(path)); }

bool isRosbag2Path(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  std::error_code ec;
  return ext == ".mcap" || ext == ".db3" || (fs::is_directory(path, ec) && looksLikeRosbag2Folder(path));
}

void registerRosbag2FrameSource() {
  auto open = [](const std::string& path, const FrameSourceOptions& o) -> std::unique_ptr<FrameSource> {
    return std::make_unique<Rosbag2FrameSource>(path, o.topic);
  };
  registerFrameSourceFactory(".mcap", open);
  registerFrameSourceFactory(".db3", open);
  registerFrameSourceFactory("rosbag2/", open);  // folders: openFrameSource asks looksLikeRosbag2Folder
}

}  // namespace vsgrasp
