#include "vsgrasp/rosbag/frame_messages.h"

#include <algorithm>
#include <cstring>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/sensor_layouts.h"

namespace vsgrasp {

namespace {

PointCloudLayout layoutOf(const sensor_msgs::PointCloud2& m) {
  PointCloudLayout l;
  l.height = m.height, l.width = m.width;
  for (const sensor_msgs::PointField& f : m.fields) l.fields.push_back({f.name, f.offset, f.datatype, f.count});
  l.is_bigendian = m.is_bigendian;
  l.point_step = m.point_step, l.row_step = m.row_step;
  l.data = m.data.data(), l.data_size = m.data.size();
  return l;
}

ImageLayout layoutOf(const sensor_msgs::Image& m) {
  return {m.height, m.width, m.encoding, bool(m.is_bigendian), m.step, m.data.data(), m.data.size()};
}

}  // namespace

PinholeIntrinsics toIntrinsics(const sensor_msgs::CameraInfo& m, const std::string& what) {
  return intrinsicsFromCameraInfo(m.width, m.height, m.K.data(), m.distortion_model, m.D, what);
}

void cloudToImages(const sensor_msgs::PointCloud2& m, const std::string& what, RgbdFrame& f, cv::Mat* xyz) {
  cloudLayoutToImages(layoutOf(m), what, f, xyz);
}

cv::Mat colourImage(const sensor_msgs::Image& m, const std::string& what) {
  return colourFromLayout(layoutOf(m), what);
}

cv::Mat depthImage(const sensor_msgs::Image& m, const std::string& what) { return depthFromLayout(layoutOf(m), what); }

sensor_msgs::CameraInfo cameraInfoOf(const PinholeIntrinsics& k, const std_msgs::Header& header) {
  sensor_msgs::CameraInfo info;
  info.header = header;
  info.width = std::uint32_t(k.width);
  info.height = std::uint32_t(k.height);
  info.distortion_model = k.distortion_model;
  info.D = k.distortion;
  const CameraInfoMatrices m = cameraInfoMatrices(k);
  std::copy(m.K.begin(), m.K.end(), info.K.begin());
  std::copy(m.R.begin(), m.R.end(), info.R.begin());
  std::copy(m.P.begin(), m.P.end(), info.P.begin());
  return info;
}

void frameToCloud(const RgbdFrame& frame, const std::string& frame_id, sensor_msgs::PointCloud2& m) {
  if (m.fields.size() != kCloudFields.size() || m.point_step != kCloudPointStep) {
    m.fields.clear();
    for (const PointFieldLayout& l : kCloudFields) {
      sensor_msgs::PointField f;
      f.name = l.name;
      f.offset = l.offset;
      f.datatype = l.datatype;
      f.count = l.count;
      m.fields.push_back(f);
    }
    m.point_step = kCloudPointStep;
    m.is_bigendian = false;
    m.is_dense = false;
  }
  m.header.stamp = ros::Time(frame.stamp_s);
  m.header.frame_id = frame_id;
  m.width = std::uint32_t(frame.width());
  m.height = std::uint32_t(frame.height());
  m.row_step = m.point_step * m.width;
  frameToCloudData(frame, m.data);
}

void frameToImages(const RgbdFrame& frame, const std::string& frame_id, sensor_msgs::Image& colour,
                   sensor_msgs::Image& depth) {
  auto fill = [&](sensor_msgs::Image& m, const cv::Mat& img, const char* encoding) {
    m.header.stamp = ros::Time(frame.stamp_s);
    m.header.frame_id = frame_id;
    m.height = std::uint32_t(img.rows);
    m.width = std::uint32_t(img.cols);
    m.encoding = encoding;
    m.is_bigendian = false;
    m.step = std::uint32_t(img.cols * img.elemSize());
    m.data.resize(std::size_t(m.step) * m.height);
    for (int v = 0; v < img.rows; ++v) std::memcpy(m.data.data() + std::size_t(v) * m.step, img.ptr(v), m.step);
  };
  fill(colour, frame.color, "bgr8");
  fill(depth, frame.depth, "32FC1");
}

}  // namespace vsgrasp
