// The YAML configuration readers (configs/*.yaml, camera_info.yaml): the first
// byte of an input picks the reader, the rest is the file. Seeds: each file of
// configs/ behind its reader's byte (tests/fuzz/corpus/yaml/NN_NAME.yaml).
#include <filesystem>

#include "fuzz_util.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/dynamixel/dynamixel_pan_tilt.h"
#include "vsgrasp/grasp/grasp_config.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/perception/object_detector.h"
#include "vsgrasp/perception/roi_extractor.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

// perception.yaml's readers look up camera_profiles.yaml beside it: the project's own.
void copyCameraProfiles() {
  static const bool done = [] {
    const fs::path to = fuzz::scratchDir() / "camera_profiles.yaml";
    fs::copy_file(fs::path(VSGRASP_CONFIG_DIR) / "camera_profiles.yaml", to, fs::copy_options::overwrite_existing);
    return true;
  }();
  (void)done;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  copyCameraProfiles();
  const std::string_view text = fuzz::bytesOf(data + 1, size - 1);
  switch (data[0] % 13) {
    case 0: {
      const std::string p = fuzz::writeScratch("camera.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadCameraConfig(p); });
      break;
    }
    case 1: {
      const std::string p = fuzz::writeScratch("camera_profiles_in.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadCameraProfiles(p); });
      break;
    }
    case 2: {
      const std::string p = fuzz::writeScratch("objects.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadObjectCatalog(p); });
      break;
    }
    case 3: {
      const std::string p = fuzz::writeScratch("robot.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadRobotModel(p); });
      break;
    }
    case 4: {
      const std::string p = fuzz::writeScratch("grasp.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadGraspConfig(p); });
      break;
    }
    case 5: {
      const std::string p = fuzz::writeScratch("profile.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadMethodProfile(p, fuzz::scratchDir().string()); });
      break;
    }
    case 6: {
      const std::string p = fuzz::writeScratch("perception.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadDetectorParams(p); });
      break;
    }
    case 7: {
      const std::string p = fuzz::writeScratch("perception.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadRoiParams(p); });
      break;
    }
    case 8: {
      const std::string p = fuzz::writeScratch("perception.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadPositionFilterParams(p); });
      break;
    }
    case 9: {
      const std::string p = fuzz::writeScratch("perception.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { loadGripperTrackerParams(p); });
      break;
    }
    case 10: {
      const std::string p = fuzz::writeScratch("pan_tilt_dynamixel.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { dynamixel::loadDynamixelPanTiltConfig(p); });
      break;
    }
    case 11: {
      const std::string p = fuzz::writeScratch("camera_info.yaml", text);
      fuzz::expectOnlyVsgraspErrors([&] { readCameraInfo(p); });
      break;
    }
    default: {  // any text through the generic reader
      fuzz::expectOnlyVsgraspErrors([&] { ConfigNode::parse(std::string(text), "fuzz.yaml").rejectUnknownKeys(); });
      break;
    }
  }
  return 0;
}
