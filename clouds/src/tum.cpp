#include "vsgrasp/clouds/tum.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"

namespace fs = std::filesystem;

namespace vsgrasp {

namespace {
constexpr double kTumDepthUnitsPerM = 5000.0;
}

std::vector<StampedFile> readTumList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open TUM list file");
  std::vector<StampedFile> out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    StampedFile f;
    if (!(ls >> f.stamp_s >> f.path) || !std::isfinite(f.stamp_s))
      throw Error(path + ":" + std::to_string(line_no) + ": expected 'timestamp filename'");
    out.push_back(f);
  }
  return out;
}

std::vector<TumAssociation> associateByStamp(const std::vector<StampedFile>& rgb, const std::vector<StampedFile>& depth,
                                             double max_dt_s) {
  struct Candidate {
    double dt;
    std::size_t r, d;
  };
  // Candidates within the window, found on rgb sorted by stamp.
  std::vector<std::size_t> order(rgb.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return rgb[a].stamp_s < rgb[b].stamp_s; });
  std::vector<Candidate> cand;
  for (std::size_t d = 0; d < depth.size(); ++d) {
    const double t = depth[d].stamp_s;
    auto lo = std::lower_bound(order.begin(), order.end(), t - max_dt_s,
                               [&](std::size_t i, double v) { return rgb[i].stamp_s < v; });
    for (auto it = lo; it != order.end() && rgb[*it].stamp_s <= t + max_dt_s; ++it)
      cand.push_back({std::abs(rgb[*it].stamp_s - t), *it, d});
  }
  std::stable_sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) { return a.dt < b.dt; });
  std::vector<bool> rgb_used(rgb.size()), depth_used(depth.size());
  std::vector<TumAssociation> out;
  for (const auto& c : cand) {
    if (rgb_used[c.r] || depth_used[c.d]) continue;
    rgb_used[c.r] = depth_used[c.d] = true;
    out.push_back({c.r, c.d});
  }
  std::sort(out.begin(), out.end(), [&](const TumAssociation& a, const TumAssociation& b) {
    return depth[a.depth].stamp_s < depth[b.depth].stamp_s;
  });
  return out;
}

PinholeIntrinsics tumDefaultIntrinsics() { return kinectDefaultIntrinsics(); }

bool isTumFolder(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::is_regular_file(fs::path(dir) / "rgb.txt", ec) &&
         fs::is_regular_file(fs::path(dir) / "depth.txt", ec);
}

TumFolderSource::TumFolderSource(const std::string& dir, double max_dt_s, std::optional<PinholeIntrinsics> intrinsics)
    : dir_(dir) {
  if (!isTumFolder(dir)) throw Error(dir + ": not a TUM RGB-D folder (needs rgb.txt and depth.txt)");
  rgb_ = readTumList((fs::path(dir) / "rgb.txt").string());
  depth_ = readTumList((fs::path(dir) / "depth.txt").string());
  pairs_ = associateByStamp(rgb_, depth_, max_dt_s);
  if (intrinsics) {
    k_ = *intrinsics;
    intrinsics_origin_ = "given";
  } else if (fs::exists(fs::path(dir) / "camera_info.yaml")) {
    k_ = readCameraInfo((fs::path(dir) / "camera_info.yaml").string());
    intrinsics_origin_ = "camera_info.yaml";
  } else {
    k_ = tumDefaultIntrinsics();
    intrinsics_origin_ = "TUM ROS default (no camera_info.yaml)";
  }
}

std::optional<RgbdFrame> TumFolderSource::next() {
  if (next_ >= pairs_.size()) return std::nullopt;
  const TumAssociation a = pairs_[next_++];
  RgbdFrame f;
  f.intrinsics = k_;
  const cv::Size size(k_.width, k_.height);
  f.depth = readDepthPng((fs::path(dir_) / depth_[a.depth].path).string(), kTumDepthUnitsPerM, size);
  f.color = readColorImage((fs::path(dir_) / rgb_[a.rgb].path).string(), size);
  f.stamp_s = depth_[a.depth].stamp_s;
  return f;
}

std::string TumFolderSource::describe() const {
  std::ostringstream s;
  s << "TUM RGB-D folder " << dir_ << ": " << pairs_.size() << " associated frames (" << rgb_.size() << " rgb, "
    << depth_.size() << " depth), intrinsics from " << intrinsics_origin_;
  return s.str();
}

TumWriter::TumWriter(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "rgb", ec);
  fs::create_directories(fs::path(dir) / "depth", ec);
  if (ec) throw Error(dir + ": cannot create TUM folder: " + ec.message());
}

void TumWriter::add(const RgbdFrame& frame) {
  validateFrame(frame, dir_);
  if (k_ && (k_->width != frame.intrinsics.width || k_->height != frame.intrinsics.height))
    throw Error(dir_ + ": all frames of a TUM folder must have the same size");
  if (!k_) k_ = frame.intrinsics;
  std::ostringstream name;
  name << std::fixed << std::setprecision(6) << frame.stamp_s << ".png";
  writeImage((fs::path(dir_) / "rgb" / name.str()).string(), frame.color);
  writeDepthPng((fs::path(dir_) / "depth" / name.str()).string(), frame.depth, kTumDepthUnitsPerM);
  rgb_.push_back({frame.stamp_s, "rgb/" + name.str()});
  depth_.push_back({frame.stamp_s, "depth/" + name.str()});
}

void TumWriter::close() {
  if (closed_) return;
  closed_ = true;
  auto write_list = [&](const std::string& file, const std::vector<StampedFile>& list, const char* what) {
    std::ostringstream out;
    out << "# " << what << " images\n# written by vsgrasp\n# timestamp filename\n"
        << std::fixed << std::setprecision(6);
    for (const auto& f : list) out << f.stamp_s << " " << f.path << "\n";
    writeFileAtomically((fs::path(dir_) / file).string(), out.str());
  };
  write_list("rgb.txt", rgb_, "color");
  write_list("depth.txt", depth_, "depth");
  if (k_) writeCameraInfo((fs::path(dir_) / "camera_info.yaml").string(), *k_);
}

TumWriter::~TumWriter() {
  try {
    close();
  } catch (...) {
    // Destructors must not throw; callers who care call close() themselves.
  }
}

}  // namespace vsgrasp
