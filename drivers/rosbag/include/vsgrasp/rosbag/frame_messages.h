#pragma once
// RgbdFrame <-> sensor_msgs, shared by the bag reader/writer and the ROS 1
// bridge (drivers/ros). Errors name `what` (file, topic, stamp).
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <opencv2/core.hpp>
#include <string>

#include "vsgrasp/clouds/rgbd_frame.h"
#include "vsgrasp/clouds/sensor_layouts.h"

namespace vsgrasp {

// K's focal lengths and centre; throws for an uncalibrated camera (K zero).
PinholeIntrinsics toIntrinsics(const sensor_msgs::CameraInfo& m, const std::string& what);
// checkIntrinsicsSize: vsgrasp/clouds/sensor_layouts.h, the conversions' own.
// K, R = I, P = [K | 0], with `header`.
sensor_msgs::CameraInfo cameraInfoOf(const PinholeIntrinsics& k, const std_msgs::Header& header);

// Organised PointCloud2 (float32 x, y, z; rgb or rgba) -> frame.depth (z, NaN
// where a coordinate is missing) and frame.color (BGR); `xyz` (CV_32FC3) too
// when given, for fitting intrinsics. Throws for an unorganised cloud,
// missing fields and sizes that disagree.
void cloudToImages(const sensor_msgs::PointCloud2& m, const std::string& what, RgbdFrame& f, cv::Mat* xyz);
// Frame -> organised PointCloud2 (x, y, z, rgb float32, 16 bytes a point, NaN
// where depth is missing), stamped with the frame's stamp. `m`'s buffer is
// reused when it already has the size.
void frameToCloud(const RgbdFrame& frame, const std::string& frame_id, sensor_msgs::PointCloud2& m);

// rgb8 or bgr8 -> BGR.
cv::Mat colourImage(const sensor_msgs::Image& m, const std::string& what);
// 16UC1 (mm) or 32FC1 (m) -> metres, NaN where missing (0 or non-finite).
cv::Mat depthImage(const sensor_msgs::Image& m, const std::string& what);
// Frame -> bgr8 colour and 32FC1 depth (metres, NaN missing: REP 118) images.
void frameToImages(const RgbdFrame& frame, const std::string& frame_id, sensor_msgs::Image& colour,
                   sensor_msgs::Image& depth);

}  // namespace vsgrasp
