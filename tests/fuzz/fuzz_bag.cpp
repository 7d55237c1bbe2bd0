// ROS 1 bags (drivers/rosbag BagFrameSource): the bag opened, its topics
// checked, and every frame read, as `vsgrasp info` / `segment` do. One input is
// a selector byte, then the bag: byte % 3 picks the topic argument (the bag's
// only PointCloud2 topic; the colour + depth Image pair; the pair with an
// explicit CameraInfo topic), so mutations reach both message paths.
// rosbag_storage itself is Debian's (not instrumented): its exceptions must
// come out as vsgrasp::Error naming the file, and nothing it returns may be
// trusted unchecked.
#include "fuzz_util.h"
#include "vsgrasp/rosbag/bag_frame_source.h"

namespace {
const char* const kTopics[] = {
    "",
    "/camera/color/image_raw,/camera/aligned_depth_to_color/image_raw",
    "/camera/color/image_raw,/camera/aligned_depth_to_color/image_raw,/camera/color/camera_info",
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string path = vsgrasp::fuzz::writeScratch("in.bag", vsgrasp::fuzz::bytesOf(data + 1, size - 1));
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
    vsgrasp::BagFrameSource src(path, kTopics[data[0] % 3]);
    (void)src.size();
    (void)src.describe();
    // A bag's frames are bounded by its bytes; the cap only keeps one input under 1 s.
    for (int i = 0; i < 64; ++i) {
      auto f = src.next();
      if (!f) break;
      vsgrasp::validateFrame(*f, "fuzz bag");
    }
  });
  return 0;
}
