// vsgrasp-viewer: pcl_viewer-style inspection of frames, ROIs, finger spaces
// and grasp runs. `--screenshot FILE.png` renders one view and exits.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/rosbag2_frame_source.h"
#include "vsgrasp/version.h"
#include "vsgrasp/viewer/scene_viewer.h"
#if VSGRASP_WITH_ROSBAG
#include "vsgrasp/rosbag/bag_frame_source.h"
#endif

int main(int argc, char** argv) {
  vsgrasp::registerRosbag2FrameSource();  // ... and ROS 2 recordings (*.mcap, *.db3, rosbag2 folders)
#if VSGRASP_WITH_ROSBAG
  vsgrasp::registerBagFrameSource();  // dataset sources may be *.bag, as in vsgrasp
#endif
  CLI::App app{
      "vsgrasp-viewer: organised clouds with ROIs, metric boxes, object estimate, finger spaces E1/E2,\n"
      "gripper estimate and camera frustum. Keys: h lists them."};
  app.set_version_flag("--version", std::string("vsgrasp-viewer ") + VSGRASP_VERSION);
  std::string what, screenshot, overlays = "all";
  vsgrasp::ViewOptions o;
  std::size_t frame = 0;
  app.add_option("source", what,
                 "a .pcd file, a PCD / TUM RGB-D / PNG-pair folder, a ROS bag, a ROS 2 recording (.mcap, .db3, rosbag2 "
                 "folder), a `vsgrasp grasp` run folder, sim or openni2")
      ->required();
  app.add_option("--object", o.object, "ROI size bounds of this object (configs/objects.yaml); sim: the object placed");
  app.add_option("--seed", o.seed, "sim: placement seed")->capture_default_str();
  app.add_option(
      "--config-dir", o.config_dir,
      "folder of the YAML configs (default: $VSGRASP_CONFIG_DIR, else ../share/vsgrasp/configs beside this program)");
  app.add_option("--frame", frame, "frame (or key frame of a run) to start at / to render")->capture_default_str();
  app.add_option("--screenshot", screenshot, "render one view from the sensor's viewpoint to this PNG and exit");
  app.add_option("--overlays", overlays, "all, none, or a comma list of rois,boxes,object,fingers,gripper,frustum")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
    const vsgrasp::Overlays shown = vsgrasp::parseOverlays(overlays);
    if (!screenshot.empty() && screenshot.size() < 5) throw vsgrasp::Error("--screenshot: expected a .png path");
    if (!screenshot.empty() && screenshot.substr(screenshot.size() - 4) != ".png")
      throw vsgrasp::Error("--screenshot '" + screenshot + "': expected a .png path");
    vsgrasp::requireDisplay();  // before any work: say so at once
    auto source = vsgrasp::openViewSource(what, o);
    if (!screenshot.empty()) {
      const vsgrasp::ViewFrame f = source->frame(frame);  // before the window: a live source may render too
      vsgrasp::SceneViewer viewer("vsgrasp-viewer: " + what);
      viewer.show(f, shown);
      viewer.viewFromSensor(f.intrinsics);
      viewer.screenshot(screenshot);
      std::printf("wrote %s (%dx%d): %s, %zu ROIs, %zu finger spaces, object %s, gripper %s\n", screenshot.c_str(),
                  f.intrinsics.width, f.intrinsics.height, f.name.c_str(), f.rois.size(), f.finger_spaces.size(),
                  f.object ? "shown" : "none", f.gripper ? "shown" : "none");
      return 0;
    }
    vsgrasp::SceneViewer viewer("vsgrasp-viewer: " + what);
    viewer.run(*source, shown);
    return 0;
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const vsgrasp::Error& e) {
    std::cerr << "vsgrasp-viewer: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "vsgrasp-viewer: internal error: " << e.what() << "\n";
    return 3;
  }
}
