// Consumer of the installed vsgrasp package: a frame -> ROIs with the installed
// configs. Usage: consumer WORK_DIR. Prints "consumer: N ROIs ...".
#include <cstdio>
#include <cstdlib>
#include <string>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/roi_extractor.h"
#include "vsgrasp/version.h"

// vsgrasp::clouds must hand its Eigen setting to every user (PCL 1.13 is C++14).
#if !defined(EIGEN_HAS_CXX17_OVERALIGN) || EIGEN_HAS_CXX17_OVERALIGN != 0
#error "EIGEN_HAS_CXX17_OVERALIGN=0 did not come with vsgrasp::clouds"
#endif
static_assert(__cplusplus >= 201703L, "vsgrasp::clouds must require C++17");

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer WORK_DIR\n");
    return 2;
  }
  const std::string work = argv[1];
  try {
    // A program outside the prefix finds the image codecs module this way.
    setenv("VSGRASP_MODULE_DIR", CONSUMER_MODULE_DIR, 1);
    using namespace vsgrasp;
    const RgbdFrame frame = demoTableScene().render(defaultSyntheticIntrinsics(), demoCameraPose());
    writePcd(work + "/frame.pcd", *frameToCloud(frame));
    writePngPair(work + "/frame", frame);
    const PcdContents back = readOrganizedPcd(work + "/frame.pcd");
    const RgbdFrame pair = readPngPair(work + "/frame");
    RoiExtractor extractor(loadRoiParams(std::string(CONSUMER_CONFIG_DIR) + "/perception.yaml"));
    const RoiResult r = extractor.extract(cloudToFrame(*back.cloud, frame.intrinsics, work + "/frame.pcd"));
    std::printf("consumer: vsgrasp %s, %zu ROIs from %ux%u frame, png pair %dx%d, EIGEN_HAS_CXX17_OVERALIGN=%d\n",
                VSGRASP_VERSION, r.rois.size(), back.cloud->width, back.cloud->height, pair.depth.cols, pair.depth.rows,
                EIGEN_HAS_CXX17_OVERALIGN);
    return r.rois.empty() ? 1 : 0;
  } catch (const vsgrasp::Error& e) {
    std::fprintf(stderr, "consumer: error: %s\n", e.what());
    return 1;
  }
}
