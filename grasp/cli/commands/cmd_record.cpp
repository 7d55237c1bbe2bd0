// `vsgrasp record`: frames from a source (the simulation, an OpenNI2 device,
// a recorded dataset) into a TUM RGB-D folder, a ROS bag and/or a ROS 2
// recording (MCAP, or a rosbag2 SQLite folder).
#include <memory>
#include <optional>

#include "command_registry.h"
#include "frame_options.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/tum.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#include "vsgrasp/rosbag2/rosbag2_frame_source.h"
#if VSGRASP_WITH_ROSBAG
#include "vsgrasp/rosbag/bag_frame_source.h"
#endif
#if VSGRASP_WITH_SIM
#include "sim_options.h"
#include "vsgrasp/sim/sim_cell.h"
#endif

namespace vsgrasp::cli {

namespace {

struct RecordOptions : CommonOptions {
  std::string source = "sim", out, scene, sensor;
  std::string to_bag, bag_topic = "/camera/depth_registered/points", frame_id = "camera_rgb_optical_frame";
  std::string to_mcap, to_rosbag2, mcap_compression = "none";
  int frames = 30;
  std::uint64_t seed = 1;
};

// Where the frames go: a TUM folder (--out), a ROS bag (--to-bag), a ROS 2
// MCAP (--to-mcap), a rosbag2 SQLite folder (--to-rosbag2), or several.
class Outputs {
 public:
  explicit Outputs(const RecordOptions& o) {
    if (o.out.empty() && o.to_bag.empty() && o.to_mcap.empty() && o.to_rosbag2.empty())
      throw Error(
          "record: give --out FOLDER (TUM RGB-D), --to-bag OUT.bag, --to-mcap OUT.mcap and/or --to-rosbag2 "
          "FOLDER");
    if (!o.to_mcap.empty())
      mcap_.emplace(o.to_mcap, Rosbag2CloudWriter::Storage::Mcap, o.bag_topic, o.frame_id,
                    o.mcap_compression == "none" ? "" : o.mcap_compression);
    if (!o.to_rosbag2.empty())
      db3_.emplace(o.to_rosbag2, Rosbag2CloudWriter::Storage::Sqlite3, o.bag_topic, o.frame_id);
    if (!o.to_bag.empty()) {
#if VSGRASP_WITH_ROSBAG
      bag_.emplace(o.to_bag, o.bag_topic, o.frame_id);
#else
      throw Error(o.to_bag + ": --to-bag: this vsgrasp was built without ROS bag support (VSGRASP_WITH_ROSBAG=OFF)");
#endif
    }
    if (!o.out.empty()) tum_.emplace(o.out);
  }
  void add(const RgbdFrame& f) {
    if (tum_) tum_->add(f);
    if (mcap_) mcap_->add(f);
    if (db3_) db3_->add(f);
#if VSGRASP_WITH_ROSBAG
    if (bag_) bag_->add(f);
#endif
  }
  void close() {
    if (tum_) tum_->close();
    if (mcap_) mcap_->close();
    if (db3_) db3_->close();
#if VSGRASP_WITH_ROSBAG
    if (bag_) bag_->close();  // renamed into place only now
#endif
  }

 private:
  std::optional<TumWriter> tum_;
  std::optional<Rosbag2CloudWriter> mcap_, db3_;
#if VSGRASP_WITH_ROSBAG
  std::optional<BagCloudWriter> bag_;
#endif
};

std::string describeOutputs(const RecordOptions& o) {
  std::string s;
  if (!o.out.empty()) s = o.out + " (TUM RGB-D layout)";
  auto also = [&](const std::string& out, const std::string& what) {
    if (!out.empty()) s += (s.empty() ? "" : " and ") + out + " (" + what + ", PointCloud2 " + o.bag_topic + ")";
  };
  also(o.to_bag, "ROS bag");
  also(o.to_mcap, "ROS 2 MCAP");
  also(o.to_rosbag2, "rosbag2 folder, SQLite");
  return s;
}

void runRecord(const RecordOptions& o) {
#if VSGRASP_WITH_SIM
  std::unique_ptr<SimCell> cell;
#endif
  std::unique_ptr<RgbdCamera> camera;
  if (o.source == "sim") {
#if VSGRASP_WITH_SIM
    const ObjectCatalog objects = loadObjectCatalog(o.config_dir + "/objects.yaml");
    cell = std::make_unique<SimCell>(simConfigWith(o.config_dir, o.scene, o.sensor), objects, o.seed);
    cell->placeObject(o.object);
    camera = std::make_unique<SimCamera>(*cell);
#else
    throw Error("record --source sim: this vsgrasp was built without the simulation (VSGRASP_WITH_SIM=OFF)");
#endif
  } else if (o.source == "openni2") {
    camera = std::make_unique<OpenNI2Camera>();
  } else {
    camera = std::make_unique<DatasetCamera>(o.source, o.frameSource());
  }
  Outputs writer(o);
  int n = 0;
  for (; n < o.frames; ++n) {
    if (auto* ds = dynamic_cast<DatasetCamera*>(camera.get())) {
      try {
        writer.add(ds->grab());
      } catch (const Error&) {
        if (ds->finished()) break;  // a recording shorter than --frames
        throw;
      }
      continue;
    }
    writer.add(camera->grab());
  }
  writer.close();
  std::printf("recorded %d frames from %s into %s\n", n, camera->name().c_str(), describeOutputs(o).c_str());
}

}  // namespace

const CommandRegistration kRecordCommand{
    {"record", "Record frames from a source into a TUM RGB-D folder, a ROS bag and/or a ROS 2 recording",
     kFrameSource | kConfigDir | kObject},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<RecordOptions>();
      cmd->add_option("--source", o->source,
                      "sim | openni2 | a dataset path (PCD, TUM, PNG pair, ROS bag, ROS 2 recording)")
          ->capture_default_str();
      cmd->add_option("--frames", o->frames, "frames to record")->check(CLI::Range(1, 1000000))->capture_default_str();
      cmd->add_option("--out", o->out, "output folder (TUM RGB-D layout)");
      cmd->add_option("--to-bag", o->to_bag,
                      "output ROS bag: organised PointCloud2 + CameraInfo, written whole or not at all");
      cmd->add_option("--to-mcap", o->to_mcap,
                      "output ROS 2 MCAP (profile ros2, CDR): organised PointCloud2 + CameraInfo, for `ros2 bag "
                      "play` (Iron on) and Foxglove");
      cmd->add_option("--to-rosbag2", o->to_rosbag2,
                      "output rosbag2 folder (metadata.yaml + SQLite .db3, schema 4): the same topics, for `ros2 bag "
                      "play` (Humble on)");
      cmd->add_option("--mcap-compression", o->mcap_compression, "--to-mcap: chunk compression")
          ->check(CLI::IsMember({"none", "lz4", "zstd"}))
          ->capture_default_str();
      cmd->add_option("--bag-topic", o->bag_topic,
                      "--to-bag, --to-mcap, --to-rosbag2: PointCloud2 topic (CameraInfo beside it)")
          ->capture_default_str();
      cmd->add_option("--frame-id", o->frame_id, "--to-bag, --to-mcap, --to-rosbag2: header frame_id")
          ->capture_default_str();
      cmd->add_option("--seed", o->seed, "sim: placement and noise seed")->capture_default_str();
      cmd->add_option("--scene", o->scene, "sim: MJCF scene file instead of sim.yaml's scene");
      cmd->add_option("--sensor", o->sensor,
                      "sim: depth sensor model instead of sim.yaml's sensor.model: structured_light (xtion) | "
                      "active_stereo (d4xx)");
      cmd->callback([o] { runRecord(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
