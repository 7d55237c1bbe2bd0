// `vsgrasp record`: frames from a source (the simulation, an OpenNI2 device,
// a recorded dataset) into a TUM RGB-D folder.
#include <memory>

#include "commands.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/tum.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#if VSGRASP_WITH_SIM
#include "sim_options.h"
#include "vsgrasp/sim/sim_cell.h"
#endif

namespace vsgrasp::cli {

namespace {

struct RecordOptions {
  std::string source = "sim", out, object = "water_bottle", config_dir = defaultConfigDir(), scene, sensor;
  int frames = 30;
  std::uint64_t seed = 1;
};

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
    camera = std::make_unique<DatasetCamera>(o.source);
  }
  TumWriter writer(o.out);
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
  std::printf("recorded %d frames from %s into %s (TUM RGB-D layout)\n", n, camera->name().c_str(), o.out.c_str());
}

}  // namespace

void addRecordCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("record", "Record frames from a source into a TUM RGB-D folder");
  auto o = std::make_shared<RecordOptions>();
  cmd->add_option("--source", o->source, "sim | openni2 | a dataset path (PCD, TUM, PNG pair)")->capture_default_str();
  cmd->add_option("--frames", o->frames, "frames to record")->check(CLI::Range(1, 1000000))->capture_default_str();
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_option("--object", o->object, "sim: object on the table")->capture_default_str();
  cmd->add_option("--seed", o->seed, "sim: placement and noise seed")->capture_default_str();
  cmd->add_option("--scene", o->scene, "sim: MJCF scene file instead of sim.yaml's scene");
  cmd->add_option("--sensor", o->sensor, "sim: depth sensor model instead of sim.yaml's sensor.model: structured_light (xtion) | active_stereo (d4xx)");
  cmd->add_option("--config-dir", o->config_dir, "folder of the YAML configs")->capture_default_str();
  cmd->callback([o] { runRecord(*o); });
}

}  // namespace vsgrasp::cli
