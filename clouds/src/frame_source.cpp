#include "vsgrasp/clouds/frame_source.h"

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/intrinsics_estimation.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/tum.h"

namespace fs = std::filesystem;

namespace vsgrasp {

std::optional<double> stampFromPcdFileName(const std::string& path) {
  static const std::regex re(R"(frame_(\d{4})(\d{2})(\d{2})T(\d{2})(\d{2})(\d{2})(\.\d+)?\.pcd$)");
  std::smatch m;
  const std::string name = fs::path(path).filename().string();
  if (!std::regex_search(name, m, re)) return std::nullopt;
  std::tm tm{};
  tm.tm_year = std::stoi(m[1]) - 1900;
  tm.tm_mon = std::stoi(m[2]) - 1;
  tm.tm_mday = std::stoi(m[3]);
  tm.tm_hour = std::stoi(m[4]);
  tm.tm_min = std::stoi(m[5]);
  tm.tm_sec = std::stoi(m[6]);
  const double frac = m[7].matched ? std::stod("0" + m[7].str()) : 0.0;
  return double(timegm(&tm)) + frac;
}

PcdFolderSource::PcdFolderSource(const std::string& path, double period_s, std::optional<PinholeIntrinsics> k,
                                 FrameSourceOptions options)
    : period_s_(period_s), intrinsics_(std::move(k)), options_(std::move(options)) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    files_.push_back(path);
  } else if (fs::is_directory(path, ec)) {
    for (const auto& e : fs::directory_iterator(path, ec))
      if (e.is_regular_file() && e.path().extension() == ".pcd") files_.push_back(e.path().string());
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) throw Error(path + ": folder holds no .pcd files");
  } else {
    throw Error(path + ": no such PCD file or folder");
  }
  intrinsics_origin_ = intrinsics_ ? "given" : "estimated from the first frame's XYZ grid";
}

std::optional<RgbdFrame> PcdFolderSource::next() {
  if (next_ >= files_.size()) return std::nullopt;
  const std::string& file = files_[next_];
  const PcdContents pcd = readOrganizedPcd(file, options_.organise);
  if (pcd.organised && options_.on_organise) options_.on_organise(file, *pcd.organised);
  // A re-projected cloud's grid is the given pinhole model, exactly.
  if (!pcd.organised && !intrinsics_) intrinsics_ = estimateIntrinsics(*pcd.cloud, file).intrinsics;
  RgbdFrame f = cloudToFrame(*pcd.cloud, pcd.organised ? *options_.organise : *intrinsics_, file);
  f.stamp_s = stampFromPcdFileName(file).value_or(double(next_) * period_s_);
  last_labels_ = pcd.labels;
  last_file_ = file;
  ++next_;
  return f;
}

std::string PcdFolderSource::describe() const {
  std::ostringstream s;
  s << "PCD " << (files_.size() == 1 ? "file " + files_[0] : "folder of " + std::to_string(files_.size()) + " files")
    << ", intrinsics " << intrinsics_origin_;
  if (options_.organise) s << " (unorganised files: re-projected with the given pinhole model)";
  return s.str();
}

namespace {
// A source of exactly one frame (a PNG-pair folder).
class SingleFrameSource : public FrameSource {
 public:
  SingleFrameSource(RgbdFrame f, std::string what) : frame_(std::move(f)), what_(std::move(what)) {}
  std::optional<RgbdFrame> next() override {
    if (done_) return std::nullopt;
    done_ = true;
    return frame_;
  }
  long size() const override { return 1; }
  std::string describe() const override { return what_; }

 private:
  RgbdFrame frame_;
  std::string what_;
  bool done_ = false;
};
}  // namespace

namespace {
std::map<std::string, FrameSourceFactory>& factories() {
  static std::map<std::string, FrameSourceFactory> by_extension;
  return by_extension;
}
}  // namespace

bool looksLikeRosbag2Folder(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(fs::path(dir) / "metadata.yaml", ec)) return true;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file(ec) && (ext == ".mcap" || ext == ".db3")) return true;
  }
  return false;
}

void registerFrameSourceFactory(const std::string& extension, FrameSourceFactory factory) {
  factories()[extension] = std::move(factory);
}

std::unique_ptr<FrameSource> openFrameSource(const std::string& path, const FrameSourceOptions& options) {
  std::error_code ec;
  // "ros:TOPIC[,TOPIC...]": a live ROS topic (drivers/ros), registered under the scheme "ros:".
  if (path.rfind("ros:", 0) == 0) {
    if (const auto it = factories().find("ros:"); it != factories().end()) return it->second(path, options);
    throw Error(path +
                ": a live ROS topic, but this vsgrasp was built without the ROS 1 bridge (VSGRASP_WITH_ROS=OFF: "
                "install libroscpp-dev and libtf2-ros-dev, then reconfigure)");
  }
  const std::string ext = fs::path(path).extension().string();
  if (const auto it = factories().find(ext); it != factories().end()) return it->second(path, options);
  if (ext == ".bag")  // before the existence check: say what is missing first
    throw Error(path +
                ": a ROS bag, but this vsgrasp was built without ROS bag support (VSGRASP_WITH_ROSBAG=OFF: "
                "install librosbag-storage-dev and libsensor-msgs-dev, then reconfigure)");
  if (!fs::exists(path, ec)) throw Error(path + ": no such file or folder");
  // A rosbag2 folder (drivers/rosbag2): metadata.yaml, or storage files without it.
  if (fs::is_directory(path, ec) && looksLikeRosbag2Folder(path))
    if (const auto it = factories().find("rosbag2/"); it != factories().end()) return it->second(path, options);
  if (!options.topic.empty())
    throw Error(path + ": topic '" + options.topic + "' given, but only ROS bags and ROS 2 recordings have topics");
  if (fs::is_regular_file(path, ec)) {
    if (fs::path(path).extension() == ".pcd")
      return std::make_unique<PcdFolderSource>(path, 1.0 / 30.0, std::nullopt, options);
    if (fs::path(path).filename() == "depth.png" || fs::path(path).filename() == "camera_info.yaml")
      return openFrameSource(fs::path(path).parent_path().string(), options);
    throw Error(path + ": unsupported file (expected .pcd, or a folder: TUM RGB-D, PNG pair, PCD files)");
  }
  if (isTumFolder(path)) return std::make_unique<TumFolderSource>(path);
  if (isPngPairFolder(path))
    return std::make_unique<SingleFrameSource>(readPngPair(path),
                                               "PNG pair " + path + ", intrinsics from camera_info.yaml");
  return std::make_unique<PcdFolderSource>(path, 1.0 / 30.0, std::nullopt, options);
}

}  // namespace vsgrasp
