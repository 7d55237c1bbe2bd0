#pragma once
// Sources of RGB-D frames: recorded datasets here; simulation and live devices
// implement the same interface in drivers/.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vsgrasp/clouds/organise.h"
#include "vsgrasp/clouds/rgbd_frame.h"

namespace vsgrasp {

struct FrameSourceOptions {
  // Pixel grid for unorganised PCD files (W x 1 lists of a pinhole frame's
  // points): they are re-projected with these intrinsics (see organise.h),
  // which then are the frame's intrinsics. Organised files are unaffected.
  std::optional<PinholeIntrinsics> organise;
  // Called for every file re-projected, e.g. to report dropped points.
  std::function<void(const std::string& file, const OrganiseStats&)> on_organise;
  // The stream inside a container file: a ROS bag's topic, or its colour and
  // depth image topics (drivers/rosbag, bag_frame_source.h). Empty: the one
  // stream that fits. An error for files that are not containers.
  std::string topic;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame, or std::nullopt at the end of the stream. Throws
  // vsgrasp::Error (naming the file or device) when a frame cannot be read.
  virtual std::optional<RgbdFrame> next() = 0;
  // Number of frames if known in advance, else -1 (live sources).
  virtual long size() const { return -1; }
  // One line saying what the source is, including where its intrinsics came from.
  virtual std::string describe() const = 0;
};

// Sorted *.pcd files of one folder. Intrinsics are estimated once from the
// first frame's XYZ grid unless given. Stamps come from PCL grabber file names
// (frame_YYYYMMDDTHHMMSS.ffffff.pcd) when they match, else index * period_s.
class PcdFolderSource : public FrameSource {
 public:
  explicit PcdFolderSource(const std::string& path_or_dir, double period_s = 1.0 / 30.0,
                           std::optional<PinholeIntrinsics> intrinsics = std::nullopt, FrameSourceOptions options = {});
  std::optional<RgbdFrame> next() override;
  long size() const override { return static_cast<long>(files_.size()); }
  std::string describe() const override;
  const std::vector<std::string>& files() const { return files_; }
  // Per-pixel labels of the frame next() last returned, when its file has a
  // `label` field (mOSD ground truth); empty otherwise.
  const std::vector<std::uint32_t>& lastLabels() const { return last_labels_; }
  const std::string& lastFile() const { return last_file_; }

 private:
  std::vector<std::string> files_;
  std::size_t next_ = 0;
  double period_s_;
  std::optional<PinholeIntrinsics> intrinsics_;
  std::string intrinsics_origin_;
  FrameSourceOptions options_;
  std::vector<std::uint32_t> last_labels_;
  std::string last_file_;
};

// Parses a PCL grabber file name stamp; nullopt if the name does not match.
std::optional<double> stampFromPcdFileName(const std::string& path);

// Opens whatever `path` is: a .pcd file, a folder of PCD files, a TUM RGB-D
// folder (rgb.txt + depth.txt), a PNG-pair folder, a rosbag2 folder, or a file
// whose extension has a registered factory (below). Throws vsgrasp::Error.
std::unique_ptr<FrameSource> openFrameSource(const std::string& path, const FrameSourceOptions& options = {});

// Readers of formats vsgrasp_clouds must not depend on (ROS bags: the ROS
// libraries, drivers/rosbag) register a factory for their file extension
// (with the dot: ".bag"); openFrameSource then opens such files with it. A
// registry rather than each command choosing the reader: every caller of
// openFrameSource (info, bench, record --source, DatasetCamera, the viewer)
// reads the format once the program has registered it. Registered by an
// explicit call (e.g. registerBagFrameSource()), not a static initialiser,
// which a static library's linker would drop. Not thread-safe: register at
// start-up.
using FrameSourceFactory =
    std::function<std::unique_ptr<FrameSource>(const std::string& path, const FrameSourceOptions& options)>;
// A folder's factory registers as "rosbag2/": openFrameSource gives it the
// folders looksLikeRosbag2Folder accepts.
void registerFrameSourceFactory(const std::string& extension, FrameSourceFactory factory);
// A metadata.yaml, or .mcap / .db3 files, in `dir`.
bool looksLikeRosbag2Folder(const std::string& dir);

}  // namespace vsgrasp
