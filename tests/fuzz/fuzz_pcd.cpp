// PCD files (clouds/pcd_io.h): parsePcd, the reader under `vsgrasp info`,
// segment, db build, detect and every PCD frame source.
#include "fuzz_util.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/pcd_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
    const vsgrasp::PcdContents c = vsgrasp::parsePcd(vsgrasp::fuzz::bytesOf(data, size), "fuzz.pcd");
    if (c.cloud->isOrganized()) vsgrasp::requireOrganized(*c.cloud, "fuzz.pcd");
  });
  return 0;
}
