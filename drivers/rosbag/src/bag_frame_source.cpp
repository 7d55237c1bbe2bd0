#include "vsgrasp/rosbag/bag_frame_source.h"
#include "vsgrasp/rosbag/frame_messages.h"

#include "bag_structure.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/intrinsics_fit.h"
#include "vsgrasp/clouds/sensor_layouts.h"

namespace fs = std::filesystem;

namespace vsgrasp {
namespace {
// A message's std_msgs/Header stamp and nothing else: pairing images by
// stamp then reads no pixels (see the Serializer below).
struct StampOnly {
  ros::Time stamp;
};

// A message M read through instantiate<Checked<M>>(): its serialised bytes'
// array lengths are checked before ros::serialization reads them, since it
// resizes a vector to the length a message claims before checking the message
// holds that much (fuzz finding timeout-d3eb9197, tests/fuzz/regressions/bag:
// a CameraInfo whose D claimed 1.6e9 doubles allocated 13 GB).
template <typename M>
struct Checked : M {};

// Walks a serialised message's fields without allocating; throws (as
// std::runtime_error: guarded() names the file and topic) when one runs past
// the message's end.
class Layout {
 public:
  Layout(const char* type, const std::uint8_t* p, std::uint32_t n) : type_(type), p_(p), n_(n), left_(n) {}
  void skip(std::uint64_t bytes, const char* field) {
    if (bytes > left_)
      fail(std::string("it ends inside ") + field + " (" + std::to_string(bytes) + " bytes, " + std::to_string(left_) +
           " left)");
    p_ += bytes, left_ -= bytes;
  }
  std::uint32_t u32(const char* field) {
    const std::uint8_t* at = p_;
    skip(4, field);
    std::uint32_t v;
    std::memcpy(&v, at, 4);  // little-endian, as the format and every machine we build for
    return v;
  }
  void string(const char* field) { skip(u32(field), field); }
  // A variable-length array's length, each element `bytes` (at least, unless `exact`).
  std::uint32_t count(const char* field, std::uint32_t bytes, const char* of, bool exact = false) {
    const std::uint32_t n = u32(field);
    if (std::uint64_t(n) * bytes > left_)
      fail(std::string(field) + " claims " + std::to_string(n) + " " + of + " (" +
           std::to_string(std::uint64_t(n) * bytes) + " bytes" + (exact ? "" : " at least") + "), " +
           std::to_string(left_) + " bytes are left");
    return n;
  }
  // An array of fixed-size elements.
  void array(const char* field, std::uint32_t bytes, const char* of) {
    skip(std::uint64_t(count(field, bytes, of, true)) * bytes, field);
  }
  void header() {
    skip(4, "header.seq");
    skip(8, "header.stamp");
    string("header.frame_id");
  }

 private:
  const char* type_;
  const std::uint8_t* p_;
  std::uint32_t n_, left_;
  [[noreturn]] void fail(const std::string& problem) const {
    throw std::runtime_error(std::string(type_) + " message of " + std::to_string(n_) + " bytes: " + problem);
  }
};

void checkLayout(const sensor_msgs::CameraInfo*, const std::uint8_t* p, std::uint32_t n) {
  Layout l("sensor_msgs/CameraInfo", p, n);
  l.header();
  l.skip(8, "height, width");
  l.string("distortion_model");
  l.array("D", 8, "float64 values");
  l.skip(8 * (9 + 9 + 12), "K, R, P");
  l.skip(4 + 4 + 4 * 4 + 1, "binning_x, binning_y, roi");
}
void checkLayout(const sensor_msgs::Image*, const std::uint8_t* p, std::uint32_t n) {
  Layout l("sensor_msgs/Image", p, n);
  l.header();
  l.skip(8, "height, width");
  l.string("encoding");
  l.skip(1 + 4, "is_bigendian, step");
  l.array("data", 1, "bytes");
}
void checkLayout(const sensor_msgs::PointCloud2*, const std::uint8_t* p, std::uint32_t n) {
  Layout l("sensor_msgs/PointCloud2", p, n);
  l.header();
  l.skip(8, "height, width");
  for (std::uint32_t i = 0, fields = l.count("fields", 4 + 4 + 1 + 4, "PointFields"); i < fields; ++i) {
    l.string("fields[].name");
    l.skip(4 + 1 + 4, "fields[].offset, datatype, count");
  }
  l.skip(1 + 4 + 4, "is_bigendian, point_step, row_step");
  l.array("data", 1, "bytes");
  l.skip(1, "is_dense");
}
}  // namespace
}  // namespace vsgrasp

namespace ros {
namespace message_traits {
// Checked<M>: M's own.
template <typename M>
struct MD5Sum<vsgrasp::Checked<M>> {
  static const char* value() { return MD5Sum<M>::value(); }
  static const char* value(const vsgrasp::Checked<M>&) { return MD5Sum<M>::value(); }
};
template <typename M>
struct DataType<vsgrasp::Checked<M>> {
  static const char* value() { return DataType<M>::value(); }
  static const char* value(const vsgrasp::Checked<M>&) { return DataType<M>::value(); }
};
template <typename M>
struct Definition<vsgrasp::Checked<M>> {
  static const char* value() { return Definition<M>::value(); }
  static const char* value(const vsgrasp::Checked<M>&) { return Definition<M>::value(); }
};
// "*": instantiate<StampOnly>() accepts any message type; the callers check
// the type from the connection first. Every type read this way starts with a
// std_msgs/Header (seq, stamp, frame_id).
template <>
struct MD5Sum<vsgrasp::StampOnly> {
  static const char* value() { return "*"; }
  static const char* value(const vsgrasp::StampOnly&) { return "*"; }
};
template <>
struct DataType<vsgrasp::StampOnly> {
  static const char* value() { return "*"; }
  static const char* value(const vsgrasp::StampOnly&) { return "*"; }
};
template <>
struct Definition<vsgrasp::StampOnly> {
  static const char* value() { return ""; }
  static const char* value(const vsgrasp::StampOnly&) { return ""; }
};
}  // namespace message_traits
namespace serialization {
template <typename M>
struct Serializer<vsgrasp::Checked<M>> {
  template <typename Stream>
  inline static void read(Stream& stream, vsgrasp::Checked<M>& m) {
    vsgrasp::checkLayout(static_cast<const M*>(nullptr), stream.getData(), stream.getLength());
    ros::serialization::deserialize(stream, static_cast<M&>(m));
  }
};
template <>
struct Serializer<vsgrasp::StampOnly> {
  template <typename Stream>
  inline static void read(Stream& stream, vsgrasp::StampOnly& m) {
    std::uint32_t seq;
    stream.next(seq);
    stream.next(m.stamp);  // the rest of the message is left unread
  }
};
}  // namespace serialization
}  // namespace ros

namespace vsgrasp {

namespace {

constexpr const char* kCloudType = "sensor_msgs/PointCloud2";
constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kInfoType = "sensor_msgs/CameraInfo";

std::string stampText(const ros::Time& t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%u.%09u", t.sec, t.nsec);
  return buf;
}

struct StampedInfo {
  ros::Time stamp;
  PinholeIntrinsics k;
};

// The CameraInfo nearest in stamp (nearestStamp: whatever the distance).
const StampedInfo& nearestInfo(const std::vector<StampedInfo>& infos, const ros::Time& t) {
  std::vector<std::int64_t> ns;
  for (const StampedInfo& i : infos) ns.push_back(std::int64_t(i.stamp.toNSec()));
  return infos[nearestStamp(ns, std::int64_t(t.toNSec()))];
}

}  // namespace

struct BagFrameSource::Impl {
  std::string path;
  rosbag::Bag bag;
  std::map<std::string, std::string> types;  // topic -> message type
  bool clouds = true;
  std::string cloud_topic, color_topic, depth_topic, info_topic;
  std::vector<StampedInfo> infos;  // sorted by stamp
  std::string intrinsics_origin;
  std::optional<PinholeIntrinsics> fitted;  // clouds without CameraInfo: from the first cloud
  // Clouds: streamed in bag order.
  std::unique_ptr<rosbag::View> view;
  rosbag::View::iterator it;
  long count = 0;
  // Image pairs: the matched colour and depth messages, in depth stamp order.
  // (MessageInstance is not assignable: indices into the two lists.)
  std::vector<rosbag::MessageInstance> color_msgs, depth_msgs;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::size_t next = 0;
  long unmatched_depth = 0;
  double tolerance_s = 0.0;

  std::string at(const std::string& topic) const { return path + ": topic " + topic; }

  // Runs a rosbag call; its exceptions (ros::Exception, std::runtime_error)
  // become vsgrasp::Error naming the file and topic.
  template <typename F>
  auto guarded(const std::string& what, F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw Error(what + ": " + e.what());
    }
  }

  std::string topicList() const {
    std::string s;
    for (const auto& [t, type] : types) s += (s.empty() ? "" : ", ") + t + " (" + type + ")";
    return s.empty() ? "none: the bag holds no messages" : s;
  }

  void requireTopic(const std::string& topic, const char* type) const {
    const auto t = types.find(topic);
    if (t == types.end()) throw Error(at(topic) + ": no such topic; the bag has " + topicList());
    if (t->second != type) throw Error(at(topic) + ": holds " + t->second + ", expected " + type);
  }

  void readInfos(const std::string& topic) {
    guarded(at(topic), [&] {
      rosbag::View v(bag, rosbag::TopicQuery(topic));
      for (const rosbag::MessageInstance& mi : v) {
        const auto m = mi.instantiate<Checked<sensor_msgs::CameraInfo>>();
        if (!m) throw Error(at(topic) + ": CameraInfo of another message version (md5sum " + mi.getMD5Sum() + ")");
        infos.push_back({m->header.stamp, toIntrinsics(*m, at(topic) + " at " + stampText(m->header.stamp))});
      }
    });
    std::stable_sort(infos.begin(), infos.end(),
                     [](const StampedInfo& a, const StampedInfo& b) { return a.stamp < b.stamp; });
  }

  void openClouds(const std::string& topic) {
    cloud_topic = topic;
    requireTopic(topic, kCloudType);
    // A CameraInfo beside the cloud (a driver's depth_registered/camera_info,
    // or ours) gives exact intrinsics; otherwise the first cloud's grid.
    const std::string info = cameraInfoTopicBeside(topic);
    if (const auto t = types.find(info); t != types.end() && t->second == kInfoType) {
      readInfos(info);
      if (!infos.empty()) info_topic = info;
    }
    intrinsics_origin = info_topic.empty() ? "estimated from the first cloud's XYZ grid" : "from " + info_topic;
    guarded(at(topic), [&] {
      view = std::make_unique<rosbag::View>(bag, rosbag::TopicQuery(topic));
      count = long(view->size());
      it = view->begin();
    });
  }

  // Each depth image takes the colour image nearest in stamp if it is within
  // half a frame period (the median step between depth stamps; 1/30 s for a
  // single image): registered streams of one camera share stamps or are
  // offset by less than that. Depth images without such a colour image are
  // skipped and counted.
  void openImages(const std::string& color, const std::string& depth, const std::string& info) {
    clouds = false;
    color_topic = color, depth_topic = depth;
    requireTopic(color, kImageType);
    requireTopic(depth, kImageType);
    if (!info.empty()) {
      info_topic = info;
    } else {
      for (const std::string& t : {cameraInfoTopicBeside(depth), cameraInfoTopicBeside(color)})
        if (types.count(t)) {
          info_topic = t;
          break;
        }
      if (info_topic.empty())
        throw Error(path + ": topics " + color + "," + depth + ": no CameraInfo at " + cameraInfoTopicBeside(depth) +
                    " or " + cameraInfoTopicBeside(color) + "; name it as a third topic (the bag has " + topicList() +
                    ")");
    }
    requireTopic(info_topic, kInfoType);
    readInfos(info_topic);
    if (infos.empty()) throw Error(at(info_topic) + ": holds no messages");
    intrinsics_origin = "from " + info_topic;
    auto stamps = [&](const std::string& topic, std::vector<rosbag::MessageInstance>& msgs) {
      return guarded(at(topic), [&] {
        std::vector<std::int64_t> out;
        rosbag::View v(bag, rosbag::TopicQuery(topic));
        for (const rosbag::MessageInstance& mi : v) {
          out.push_back(std::int64_t(mi.instantiate<StampOnly>()->stamp.toNSec()));
          msgs.push_back(mi);
        }
        return out;
      });
    };
    const std::vector<std::int64_t> c = stamps(color, color_msgs), d = stamps(depth, depth_msgs);
    StampPairing p = pairByStamp(c, d);
    pairs = std::move(p.pairs);
    tolerance_s = p.tolerance_s;
    unmatched_depth = p.unmatched_depth;
  }

  std::optional<RgbdFrame> nextCloud() {
    const std::string what_topic = at(cloud_topic);
    return guarded(what_topic, [&]() -> std::optional<RgbdFrame> {
      if (it == view->end()) return std::nullopt;
      const auto m = it->instantiate<Checked<sensor_msgs::PointCloud2>>();
      if (!m) throw Error(what_topic + ": PointCloud2 of another message version (md5sum " + it->getMD5Sum() + ")");
      const std::string what = what_topic + " at " + stampText(m->header.stamp);
      RgbdFrame f;
      cv::Mat xyz;
      const bool fit = info_topic.empty() && !fitted;
      cloudToImages(*m, what, f, fit ? &xyz : nullptr);
      if (fit) fitted = estimateIntrinsics(xyz, what).intrinsics;
      f.intrinsics = info_topic.empty() ? *fitted : nearestInfo(infos, m->header.stamp).k;
      checkIntrinsicsSize(f.intrinsics, f.depth, what, "cloud", info_topic.empty() ? "the first cloud" : info_topic);
      f.stamp_s = m->header.stamp.toSec();
      if (!m->header.frame_id.empty()) f.frame_id = m->header.frame_id;
      ++it;
      return f;
    });
  }

  std::optional<RgbdFrame> nextPair() {
    if (next >= pairs.size()) return std::nullopt;
    const rosbag::MessageInstance& cm = color_msgs[pairs[next].first];
    const rosbag::MessageInstance& dm = depth_msgs[pairs[next].second];
    const auto d = guarded(at(depth_topic), [&] { return dm.instantiate<Checked<sensor_msgs::Image>>(); });
    const auto c = guarded(at(color_topic), [&] { return cm.instantiate<Checked<sensor_msgs::Image>>(); });
    if (!d) throw Error(at(depth_topic) + ": Image of another message version (md5sum " + dm.getMD5Sum() + ")");
    if (!c) throw Error(at(color_topic) + ": Image of another message version (md5sum " + cm.getMD5Sum() + ")");
    const std::string dwhat = at(depth_topic) + " at " + stampText(d->header.stamp);
    cv::Mat depth = depthImage(*d, dwhat);
    cv::Mat colour = colourImage(*c, at(color_topic) + " at " + stampText(c->header.stamp));
    RgbdFrame f = pairedFrame(std::move(colour), std::move(depth), nearestInfo(infos, d->header.stamp).k,
                              d->header.stamp.toSec(), d->header.frame_id, dwhat, color_topic, info_topic);
    ++next;
    return f;
  }
};

BagFrameSource::BagFrameSource(const std::string& path, const std::string& topic_spec) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path + ": no such file");
  if (!fs::is_regular_file(path, ec)) throw Error(path + ": not a ROS bag file (a folder?)");
  // rosbag trusts the file's lengths and offsets (a corrupt one makes it
  // allocate gigabytes or read outside its buffers): ours are checked first.
  checkBagStructure(path);
  // A rosbag::Bag loads its encryption plugin (pluginlib: librosbag_default_encryption_plugins,
  // gpgme) when constructed and unloads it when destroyed, ~80 ms a bag: none is made for a
  // file that failed the check.
  impl_ = std::make_unique<Impl>();
  Impl& b = *impl_;
  b.path = path;
  try {
    b.bag.open(path, rosbag::bagmode::Read);
    rosbag::View all(b.bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) b.types[c->topic] = c->datatype;
  } catch (const std::exception& e) {
    throw Error(path + ": not a readable ROS bag, or a truncated one (rosbag: " + std::string(e.what()) + ")");
  }
  std::vector<std::string> clouds;
  for (const auto& [t, type] : b.types)
    if (type == kCloudType) clouds.push_back(t);
  const TopicChoice c = chooseTopics(path, topic_spec, clouds, "bag", b.topicList());
  if (!c.cloud.empty())
    b.openClouds(c.cloud);
  else
    b.openImages(c.colour, c.depth, c.camera_info);
}

BagFrameSource::~BagFrameSource() = default;

std::optional<RgbdFrame> BagFrameSource::next() { return impl_->clouds ? impl_->nextCloud() : impl_->nextPair(); }

long BagFrameSource::size() const { return impl_->clouds ? impl_->count : long(impl_->pairs.size()); }

std::string BagFrameSource::describe() const {
  const Impl& b = *impl_;
  std::ostringstream s;
  if (b.clouds) {
    s << "ROS bag " << b.path << ", PointCloud2 " << b.cloud_topic;
  } else {
    s << "ROS bag " << b.path << ", Image " << b.color_topic << " + " << b.depth_topic << " (matched by stamp within "
      << 1000.0 * b.tolerance_s << " ms";
    if (b.unmatched_depth) s << "; " << b.unmatched_depth << " depth images without colour skipped";
    s << ")";
  }
  s << ", intrinsics " << b.intrinsics_origin;
  return s.str();
}

void registerBagFrameSource() {
  registerFrameSourceFactory(".bag", [](const std::string& path, const FrameSourceOptions& o) {
    return std::make_unique<BagFrameSource>(path, o.topic);
  });
}

// ---------------------------------------------------------------------------

struct BagCloudWriter::Impl {
  std::string path, tmp, topic, info_topic, frame_id;
  rosbag::Bag bag;
  bool closed = false;
  sensor_msgs::PointCloud2 cloud;  // reused: its layout is fixed
};

BagCloudWriter::BagCloudWriter(const std::string& path, const std::string& topic, const std::string& frame_id)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  w.topic = absoluteTopic(topic);
  w.info_topic = cameraInfoTopicBeside(w.topic);
  w.frame_id = frame_id;
  if (w.topic.size() < 2 || w.topic == w.info_topic)
    throw Error(path + ": topic '" + topic + "' is not a usable point cloud topic name");
  const fs::path dest(path);
  std::error_code ec;
  if (dest.has_parent_path() && !fs::is_directory(dest.parent_path(), ec))
    throw Error(path + ": folder " + dest.parent_path().string() + " does not exist");
  w.tmp = (dest.parent_path() / (".tmp-" + dest.filename().string())).string();
  try {
    w.bag.open(w.tmp, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot write (" + e.what() + ")");
  }
}

BagCloudWriter::~BagCloudWriter() {
  if (impl_->closed) return;
  try {
    impl_->bag.close();
  } catch (...) {
  }
  std::error_code ec;
  fs::remove(impl_->tmp, ec);
}

void BagCloudWriter::add(const RgbdFrame& frame) {
  Impl& w = *impl_;
  if (w.closed) throw Error(w.path + ": add() after close()");
  validateFrame(frame, w.path);
  if (!(frame.stamp_s >= 0.0))
    throw Error(w.path + ": frame stamp " + std::to_string(frame.stamp_s) + " s is negative");
  sensor_msgs::PointCloud2& m = w.cloud;
  frameToCloud(frame, w.frame_id, m);
  const sensor_msgs::CameraInfo info = cameraInfoOf(frame.intrinsics, m.header);
  // Bag record times must be after ros::TIME_MIN; a stamp of 0 (a
  // simulation's first frame) is recorded at it, its header keeps 0.
  const ros::Time t = std::max(m.header.stamp, ros::TIME_MIN);
  try {
    w.bag.write(w.topic, t, m);
    w.bag.write(w.info_topic, t, info);
  } catch (const std::exception& e) {
    throw Error(w.path + ": topic " + w.topic + ": cannot write (" + e.what() + ")");
  }
}

void BagCloudWriter::close() {
  Impl& w = *impl_;
  if (w.closed) return;
  try {
    w.bag.close();
  } catch (const std::exception& e) {
    throw Error(w.path + ": cannot write (" + e.what() + ")");
  }
  w.closed = true;
  std::error_code ec;
  fs::rename(w.tmp, w.path, ec);
  if (ec) {
    fs::remove(w.tmp, ec);
    throw Error(w.path + ": cannot move the written bag into place: " + ec.message());
  }
}

}  // namespace vsgrasp
