// `vsgrasp bench read SOURCE [--topic T] [--frames N]`: how fast a frame
// source delivers frames (reading and decoding only, one thread), e.g. a ROS
// bag's PointCloud2 topic. A benchmark: it prints frames/s and asserts nothing.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include "command_registry.h"
#include "frame_options.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/stopwatch.h"

namespace vsgrasp::cli {

namespace {

struct ReadOptions : CommonOptions {
  std::string source;
  int passes = 3;
};

void runRead(const ReadOptions& o) {
  double best_fps = 0.0;
  long frames = 0;
  std::string what;
  for (int pass = 0; pass < o.passes; ++pass) {  // pass 1 warms the page cache; the best pass is reported
    const auto t0 = std::chrono::steady_clock::now();
    auto source = openFrameSource(o.source, o.frameSource());
    long n = 0;
    std::size_t pixels = 0;
    while (auto f = source->next()) ++n, pixels += std::size_t(f->width()) * std::size_t(f->height());
    const double s = msSince(t0) / 1000.0;
    if (n == 0) throw Error(o.source + ": holds no frames");
    std::printf("pass %d: %ld frames (%.1f Mpx) in %.3f s: %.1f frames/s\n", pass + 1, n, double(pixels) / 1e6, s,
                double(n) / s);
    best_fps = std::max(best_fps, double(n) / s), frames = n, what = source->describe();
  }
  std::printf("%s\nread: %.1f frames/s (best of %d passes, %ld frames each, open included)\n", what.c_str(), best_fps,
              o.passes, frames);
}

}  // namespace

const CommandRegistration kBenchReadCommand{
    {"bench read", "Frame source read speed (frames/s): PCD, TUM, PNG pair, ROS bag or ROS 2 recording", kFrameSource},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<ReadOptions>();
      cmd->add_option("SOURCE", o->source, "file or folder")->required();
      cmd->add_option("--passes", o->passes, "reads of the whole source")
          ->check(CLI::Range(1, 100))
          ->capture_default_str();
      cmd->callback([o] { runRead(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
