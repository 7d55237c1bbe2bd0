// OpenNI2 live camera (Asus Xtion PRO LIVE, Kinect) through PCL's grabber.
// Its own translation unit: the PCL grabber headers are heavy.
#include <pcl/io/openni2_grabber.h>

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/intrinsics_estimation.h"
#include "vsgrasp/drivers/rgbd_camera.h"

namespace vsgrasp {

struct OpenNI2Camera::Impl {
  std::unique_ptr<pcl::io::OpenNI2Grabber> grabber;
  std::mutex mutex;
  std::condition_variable ready;
  Cloud::ConstPtr latest;
  std::uint64_t count = 0;
  double timeout_s = 2.0;
  std::string id;
  std::optional<PinholeIntrinsics> k;
};

OpenNI2Camera::OpenNI2Camera(const std::string& device_id, double timeout_s) : impl_(std::make_unique<Impl>()) {
  impl_->timeout_s = timeout_s;
  impl_->id = device_id.empty() ? "the first OpenNI2 device" : "OpenNI2 device '" + device_id + "'";
  try {
    impl_->grabber = std::make_unique<pcl::io::OpenNI2Grabber>(device_id);
  } catch (const std::exception& e) {
    throw Error("no OpenNI2 device: cannot open " + impl_->id + " (" + e.what() +
                "); plug in an Asus Xtion PRO LIVE or Kinect and check its USB permissions (docs/real-robot.md)");
  }
  std::function<void(const Cloud::ConstPtr&)> cb = [this](const Cloud::ConstPtr& c) {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->latest = c;
    ++impl_->count;
    impl_->ready.notify_all();
  };
  impl_->grabber->registerCallback(cb);
  impl_->grabber->start();
}

OpenNI2Camera::~OpenNI2Camera() {
  if (impl_ && impl_->grabber && impl_->grabber->isRunning()) impl_->grabber->stop();
}

RgbdFrame OpenNI2Camera::grab() {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  const std::uint64_t seen = impl_->count;
  if (!impl_->ready.wait_for(lock, std::chrono::duration<double>(impl_->timeout_s),
                             [&] { return impl_->count > seen; }))
    throw Error(impl_->id + ": no frame within " + std::to_string(impl_->timeout_s) + " s (device stopped?)");
  const Cloud::ConstPtr cloud = impl_->latest;
  lock.unlock();
  if (!impl_->k) impl_->k = estimateIntrinsics(*cloud, impl_->id).intrinsics;
  return cloudToFrame(*cloud, *impl_->k, impl_->id);
}

std::string OpenNI2Camera::name() const { return impl_->id; }

}  // namespace vsgrasp
