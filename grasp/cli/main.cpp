// vsgrasp: depth-based visual servoing for low-accuracy arms.
#include <iostream>

#include "command_registry.h"
#include "vsgrasp/clouds/crash_handler.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/heap_tuning.h"
#include "vsgrasp/rosbag2/rosbag2_frame_source.h"
#include "vsgrasp/version.h"
#if VSGRASP_WITH_ROSBAG
#include "vsgrasp/rosbag/bag_frame_source.h"
#endif
#if VSGRASP_WITH_ROS
#include "vsgrasp/ros/ros_bridge.h"
#endif

int main(int argc, char** argv) {
  vsgrasp::installCrashHandler("vsgrasp");  // a fatal signal leaves a backtrace
  vsgrasp::tuneHeapForLargeBuffers();       // first frames as fast as later ones
  vsgrasp::registerRosbag2FrameSource();    // *.mcap, *.db3, rosbag2 folders
#if VSGRASP_WITH_ROSBAG
  vsgrasp::registerBagFrameSource();  // openFrameSource() reads *.bag from here on
#endif
#if VSGRASP_WITH_ROS
  vsgrasp::registerRosFrameSource();  // ... and "ros:TOPIC" live topics
#endif
  CLI::App app{"vsgrasp: depth-based visual servoing and grasping with a low-accuracy arm"};
  app.set_version_flag("--version", std::string("vsgrasp ") + VSGRASP_VERSION);
  app.require_subcommand(1);
  try {
    // Inside the try: option defaults look up the configs folder (defaultConfigDir()),
    // which throws naming the places searched when there is none.
    vsgrasp::cli::addRegisteredCommands(app);  // each command registers itself (command_registry.h)
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const vsgrasp::Error& e) {
    std::cerr << "vsgrasp: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "vsgrasp: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
