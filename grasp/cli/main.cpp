// vsgrasp: depth-based visual servoing for low-accuracy arms.
#include <iostream>

#include "commands.h"
#include "vsgrasp/clouds/crash_handler.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/heap_tuning.h"
#include "vsgrasp/version.h"
#if VSGRASP_WITH_ROSBAG
#include "vsgrasp/rosbag/bag_frame_source.h"
#endif
#if VSGRASP_WITH_ROS
#include "vsgrasp/ros/ros_bridge.h"
#endif

int main(int argc, char** argv) {
  vsgrasp::installCrashHandler("vsgrasp");  // a fatal signal leaves a backtrace
  vsgrasp::tuneHeapForLargeBuffers();  // first frames as fast as later ones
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
    vsgrasp::cli::addInfoCommand(app);
    vsgrasp::cli::addDemoCommand(app);
    vsgrasp::cli::addSegmentCommand(app);
    auto* bench = app.add_subcommand("bench", "Benchmarks: figures and ratios measured in one run");
    bench->require_subcommand(1);
    vsgrasp::cli::addBenchSegmentCommand(*bench);
    vsgrasp::cli::addBenchReadCommand(*bench);
    vsgrasp::cli::addBenchFeaturesCommand(*bench);
    vsgrasp::cli::addFeaturesCommand(app);
    vsgrasp::cli::addBenchDbCommand(*bench);
    vsgrasp::cli::addBenchDynamixelCommand(*bench);
    vsgrasp::cli::addPanTiltCommand(app);
    vsgrasp::cli::addDbCommand(app);
    vsgrasp::cli::addDetectCommand(app);
    vsgrasp::cli::addRecordCommand(app);
#if VSGRASP_WITH_SIM
    vsgrasp::cli::addSimCommand(app);
    vsgrasp::cli::addBenchSimCommand(*bench);
    vsgrasp::cli::addGraspCommand(app);
    vsgrasp::cli::addBenchPerceptionCommand(*bench);
    vsgrasp::cli::addBenchSoakCommand(*bench);
    vsgrasp::cli::addBenchKinematicsCommand(*bench);
    vsgrasp::cli::addBenchFaultsCommand(*bench);
#else
    vsgrasp::cli::addWithoutSimCommands(app, *bench);
#endif
#if VSGRASP_WITH_ROS
    vsgrasp::cli::addRosCommand(app);
#if VSGRASP_WITH_SIM
    vsgrasp::cli::addRosSimCommand(app);
#endif
#endif
    vsgrasp::cli::addTrialsCommand(app);
    vsgrasp::cli::addReportCommand(app);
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
