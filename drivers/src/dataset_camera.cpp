#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/rgbd_camera.h"

namespace vsgrasp {

DatasetCamera::DatasetCamera(const std::string& path, const FrameSourceOptions& options)
    : path_(path), source_(openFrameSource(path, options)) {}

RgbdFrame DatasetCamera::grab() {
  auto f = source_->next();
  if (!f) {
    finished_ = true;
    throw Error(path_ + ": end of the recorded frames");
  }
  return *f;
}

}  // namespace vsgrasp
