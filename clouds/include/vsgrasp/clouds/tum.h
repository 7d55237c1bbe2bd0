#pragma once
// TUM RGB-D benchmark folders: rgb.txt and depth.txt list "stamp path" lines
// ('#' comments); depth PNGs are 16-bit with 5000 units per metre.
#include <optional>
#include <string>
#include <vector>

#include "vsgrasp/clouds/frame_source.h"

namespace vsgrasp {

struct StampedFile {
  double stamp_s;
  std::string path;  // relative to the dataset folder
};

// Parses a TUM list file; throws vsgrasp::Error naming file and line.
std::vector<StampedFile> readTumList(const std::string& path);

struct TumAssociation {
  std::size_t rgb, depth;  // indices into the two lists
};
// Pairs each depth image with the rgb image nearest in time, one-to-one,
// closest pairs first, discarding pairs further apart than max_dt_s (the TUM
// tools' associate.py rule). Result sorted by depth stamp.
std::vector<TumAssociation> associateByStamp(const std::vector<StampedFile>& rgb, const std::vector<StampedFile>& depth,
                                             double max_dt_s);

// The intrinsics TUM publish as the "ROS default" for uncalibrated use.
PinholeIntrinsics tumDefaultIntrinsics();

class TumFolderSource : public FrameSource {
 public:
  // Intrinsics: `intrinsics` if given, else DIR/camera_info.yaml if present,
  // else tumDefaultIntrinsics() (and describe() says which).
  explicit TumFolderSource(const std::string& dir, double max_dt_s = 0.02,
                           std::optional<PinholeIntrinsics> intrinsics = std::nullopt);
  std::optional<RgbdFrame> next() override;
  long size() const override { return static_cast<long>(pairs_.size()); }
  std::string describe() const override;

 private:
  std::string dir_;
  std::vector<StampedFile> rgb_, depth_;
  std::vector<TumAssociation> pairs_;
  std::size_t next_ = 0;
  PinholeIntrinsics k_;
  std::string intrinsics_origin_;
};

bool isTumFolder(const std::string& dir);

// Writes frames as a TUM folder (rgb/, depth/, rgb.txt, depth.txt,
// camera_info.yaml). Frames are added one at a time; the
// list files are rewritten atomically on close().
class TumWriter {
 public:
  explicit TumWriter(const std::string& dir);
  void add(const RgbdFrame& frame);
  void close();
  ~TumWriter();

 private:
  std::string dir_;
  std::vector<StampedFile> rgb_, depth_;
  std::optional<PinholeIntrinsics> k_;
  bool closed_ = false;
};

}  // namespace vsgrasp
