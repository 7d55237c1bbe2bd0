// The only translation unit that includes PCL's visualisation (VTK) headers.
#include "vsgrasp/viewer/scene_viewer.h"

#include <pcl/conversions.h>
#include <pcl/visualization/image_viewer.h>
#include <pcl/visualization/pcl_visualizer.h>
#include <vtkMatrix4x4.h>
#include <vtkPolyData.h>
#include <vtkSphereSource.h>
#include <vtkTransform.h>

#include <Eigen/Eigenvalues>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/error.h"

namespace fs = std::filesystem;

namespace vsgrasp {

Overlays parseOverlays(const std::string& list) {
  Overlays o;
  if (list == "all") return o;
  o = Overlays{false, false, false, false, false, false};
  if (list == "none" || list.empty()) return o;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "rois")
      o.rois = true;
    else if (item == "boxes")
      o.boxes = true;
    else if (item == "object")
      o.object = true;
    else if (item == "fingers")
      o.fingers = true;
    else if (item == "gripper")
      o.gripper = true;
    else if (item == "frustum")
      o.frustum = true;
    else
      throw Error("--overlays: unknown overlay '" + item +
                  "' (expected all, none or a comma list of rois, boxes, object, fingers, gripper, frustum)");
  }
  return o;
}

std::string viewerKeyHelp() {
  return "keys (pcl_viewer's):\n"
         "  h        this help (PCL prints its own list too)\n"
         "  j        screenshot (screenshot-<time>.png in the working folder)\n"
         "  r        reset the camera\n"
         "  + / -    point size\n"
         "  1 - 9    colour handlers: 1 RGB, 2 depth (z), 3 x, 4 y\n"
         "  q        quit\n"
         "keys (vsgrasp-viewer's):\n"
         "  n / p    next / previous frame\n"
         "  s        back to the sensor's viewpoint\n"
         "  i        ROIs (one colour each)\n"
         "  b        their metric boxes (yellow)\n"
         "  k        object estimate (orange cylinder)\n"
         "  m        finger spaces E1/E2 (cyan)\n"
         "  y        gripper estimate, 2-sigma ellipsoid and path (white)\n"
         "  z        camera frustum (grey)\n"
         "  d        next 2D debug image (second window)\n";
}

struct SceneViewer::Impl {
  pcl::visualization::PCLVisualizer::Ptr vis;
  std::unique_ptr<pcl::visualization::ImageViewer> images;
  ViewFrame current;
  Overlays overlays;
  std::size_t image_index = 0;
  int shapes = 0;

  static void rgb(const unsigned char c[3], double& r, double& g, double& b) {
    r = c[0] / 255.0, g = c[1] / 255.0, b = c[2] / 255.0;
  }

  std::string id(const char* kind) { return std::string(kind) + std::to_string(shapes++); }

  // The simulated camera renders with its own (EGL) context on this thread: VTK's GLX
  // context must not stay current between our renders. VTK makes it current again itself.
  void release() { vis->getRenderWindow()->ReleaseCurrent(); }
  // After the image window rendered its context may be the current one: take ours, then let go.
  void settle() {
    vis->getRenderWindow()->MakeCurrent();
    release();
  }

  void line(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const unsigned char c[3], double width = 1) {
    double r, g, bl;
    rgb(c, r, g, bl);
    const std::string name = id("line");
    vis->addLine(pcl::PointXYZ(float(a.x()), float(a.y()), float(a.z())),
                 pcl::PointXYZ(float(b.x()), float(b.y()), float(b.z())), r, g, bl, name);
    vis->setShapeRenderingProperties(pcl::visualization::PCL_VISUALIZER_LINE_WIDTH, width, name);
  }

  void box(const OrientedBox& bx, const unsigned char c[3]) {
    const auto k = bx.corners();
    for (int i = 0; i < 8; ++i)
      for (int bit : {1, 2, 4})
        if (!(i & bit)) line(k[i], k[i | bit], c, 2);
  }

  void draw() {
    vis->removeAllPointClouds();
    vis->removeAllShapes();
    shapes = 0;
    const ViewFrame& f = current;
    if (!f.cloud) return;
    drawCloud(f);
    if (overlays.boxes)
      for (const OrientedBox& b : f.roi_boxes) box(b, OverlayColours::box);
    if (overlays.fingers)
      for (const OrientedBox& b : f.finger_spaces) box(b, OverlayColours::fingers);
    if (overlays.object && f.object) drawObject(*f.object);
    if (overlays.gripper) {
      for (std::size_t i = 5; i < f.gripper_path.size(); i += 5)
        line(f.gripper_path[i - 5], f.gripper_path[i], OverlayColours::gripper, 1);
      if (f.gripper) drawGripperEllipsoid(*f.gripper);
    }
    if (overlays.frustum && f.intrinsics.valid()) drawFrustum(f.intrinsics);
    vis->addText(f.name, 10, 10, 12, 0.8, 0.8, 0.8, id("label"));
  }

  // The RGB cloud, with the ROI points recoloured (one cloud: no z-fighting).
  void drawCloud(const ViewFrame& f) {
    Cloud::Ptr shown(new Cloud(*f.cloud));
    if (overlays.rois)
      for (std::size_t i = 0; i < f.rois.size(); ++i) {
        const unsigned char* c = OverlayColours::roi[i % 6];
        for (const auto idx : f.rois[i].indices) {
          auto& p = (*shown)[idx];
          p.r = c[0], p.g = c[1], p.b = c[2];
        }
      }
    // As pcl_viewer: a PCLPointCloud2 with one colour handler per key (1 RGB, 2 z, 3 x, 4 y).
    auto blob = std::make_shared<pcl::PCLPointCloud2>();
    pcl::toPCLPointCloud2(*shown, *blob);
    using Blob = pcl::PCLPointCloud2;
    const auto geometry = std::make_shared<pcl::visualization::PointCloudGeometryHandlerXYZ<Blob>>(blob);
    const Eigen::Vector4f origin = Eigen::Vector4f::Zero();
    const Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
    vis->addPointCloud(blob, geometry, std::make_shared<pcl::visualization::PointCloudColorHandlerRGBField<Blob>>(blob),
                       origin, orientation, "cloud");
    for (const char* field : {"z", "x", "y"})
      vis->addPointCloud(blob, geometry,
                         std::make_shared<pcl::visualization::PointCloudColorHandlerGenericField<Blob>>(blob, field),
                         origin, orientation, "cloud");
    vis->setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_POINT_SIZE, 2, "cloud");
  }

  void drawObject(const CylinderOverlay& object) {
    pcl::ModelCoefficients m;
    m.values = {float(object.base.x()), float(object.base.y()), float(object.base.z()), float(object.axis.x()),
                float(object.axis.y()), float(object.axis.z()), float(object.radius_m)};
    const std::string name = id("object");
    vis->addCylinder(m, name);
    double r, g, b;
    rgb(OverlayColours::object, r, g, b);
    vis->setShapeRenderingProperties(pcl::visualization::PCL_VISUALIZER_COLOR, r, g, b, name);
    vis->setShapeRenderingProperties(pcl::visualization::PCL_VISUALIZER_OPACITY, 0.6, name);
  }

  // The 2-sigma ellipsoid: a unit sphere scaled along the covariance's eigenvectors.
  void drawGripperEllipsoid(const GripperOverlay& gripper) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(gripper.covariance);
    const Eigen::Vector3d sd = es.eigenvalues().cwiseMax(1e-8).cwiseSqrt() * 2;
    auto sphere = vtkSmartPointer<vtkSphereSource>::New();
    sphere->SetRadius(1.0);
    sphere->SetThetaResolution(24);
    sphere->SetPhiResolution(16);
    sphere->Update();
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = es.eigenvectors() * sd.cwiseMax(0.003).asDiagonal();
    T.topRightCorner<3, 1>() = gripper.position;
    auto mat = vtkSmartPointer<vtkMatrix4x4>::New();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) mat->SetElement(r, c, T(r, c));
    auto tf = vtkSmartPointer<vtkTransform>::New();
    tf->SetMatrix(mat);
    const std::string name = id("gripper");
    vis->addModelFromPolyData(sphere->GetOutput(), tf, name);
    double r, g, b;
    rgb(OverlayColours::gripper, r, g, b);
    vis->setShapeRenderingProperties(pcl::visualization::PCL_VISUALIZER_COLOR, r, g, b, name);
    vis->setShapeRenderingProperties(pcl::visualization::PCL_VISUALIZER_OPACITY, 0.5, name);
  }

  void drawFrustum(const PinholeIntrinsics& k) {
    const double d = 0.3;  // m: how far the frustum is drawn
    std::array<Eigen::Vector3d, 4> c;
    const double us[4] = {0, double(k.width), double(k.width), 0}, vs[4] = {0, 0, double(k.height), double(k.height)};
    for (int i = 0; i < 4; ++i) c[i] = Eigen::Vector3d((us[i] - k.cx) / k.fx * d, (vs[i] - k.cy) / k.fy * d, d);
    for (int i = 0; i < 4; ++i) {
      line(Eigen::Vector3d::Zero(), c[i], OverlayColours::frustum, 1);
      line(c[i], c[(i + 1) % 4], OverlayColours::frustum, 1);
    }
  }

  void showImage(bool say) {
    if (current.images.empty()) return;
    if (!images) images = std::make_unique<pcl::visualization::ImageViewer>("vsgrasp-viewer: 2D debug images");
    image_index %= current.images.size();
    const auto& [name, bgr] = current.images[image_index];
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, bgr.channels() == 1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
    if (!rgb.isContinuous()) rgb = rgb.clone();
    images->showRGBImage(rgb.data, unsigned(rgb.cols), unsigned(rgb.rows));
    if (say) std::printf("debug image %zu/%zu: %s\n", image_index + 1, current.images.size(), name.c_str());
    std::fflush(stdout);
    settle();
  }
};

SceneViewer::SceneViewer(const std::string& title) : impl_(std::make_unique<Impl>()) {
  requireDisplay();
  impl_->vis.reset(new pcl::visualization::PCLVisualizer(title));
  impl_->vis->setBackgroundColor(0, 0, 0);
  impl_->release();
}

SceneViewer::~SceneViewer() {
  // Shapes first: PCLVisualizer's destructor leaves its shape actors, the cloud
  // actors and the render window alive when shapes are still added (PCL 1.13;
  // LeakSanitizer: 33 MB from a window with lines or a cylinder, none without).
  if (impl_ && impl_->vis) {
    impl_->vis->removeAllShapes();
    impl_->vis->removeAllPointClouds();
  }
}

void SceneViewer::show(const ViewFrame& f, const Overlays& o) {
  impl_->current = f;
  impl_->overlays = o;
  impl_->draw();
}

void SceneViewer::viewFromSensor(const PinholeIntrinsics& k) {
  if (!k.valid()) return;
  auto& v = *impl_->vis;
  v.setSize(k.width, k.height);
  // Optical frame: x right, y down, z forward; VTK's view-up points to the top of the screen.
  v.setCameraPosition(0, 0, 0, 0, 0, 1, 0, -1, 0);
  v.setCameraFieldOfView(2 * std::atan(k.height / (2.0 * k.fy)));
  v.setCameraClipDistances(0.01, 50);
}

void SceneViewer::screenshot(const std::string& png) {
  impl_->vis->spinOnce(1, true);
  writeViaTemporary(png, [&](const std::string& tmp) {
    impl_->vis->saveScreenshot(tmp);
    return fs::exists(tmp) && fs::file_size(tmp) > 0;
  });
  impl_->release();
}

void SceneViewer::run(ViewSource& source, Overlays o) {
  Impl& m = *impl_;
  std::size_t index = 0;
  bool dirty = false, reset_view = false, next_image = false;
  std::printf("%s\n%s", source.describe().c_str(), viewerKeyHelp().c_str());
  std::fflush(stdout);
  m.vis->registerKeyboardCallback([&](const pcl::visualization::KeyboardEvent& e) {
    if (!e.keyDown()) return;
    switch (e.getKeyCode()) {
      case 'h':
        std::printf("%s", viewerKeyHelp().c_str()), std::fflush(stdout);
        break;
      case 'n':
        ++index, dirty = true;
        break;
      case 'p':
        if (index > 0) --index, dirty = true;
        break;
      case 's':
        reset_view = true;
        break;
      case 'i':
        o.rois = !o.rois, dirty = true;
        break;
      case 'b':
        o.boxes = !o.boxes, dirty = true;
        break;
      case 'k':
        o.object = !o.object, dirty = true;
        break;
      case 'm':
        o.fingers = !o.fingers, dirty = true;
        break;
      case 'y':
        o.gripper = !o.gripper, dirty = true;
        break;
      case 'z':
        o.frustum = !o.frustum, dirty = true;
        break;
      case 'd':
        next_image = true;
        break;
      default:
        break;
    }
  });
  auto load = [&] {
    if (!source.live() && index >= source.size()) index = source.size() - 1;
    try {
      show(source.frame(index), o);
    } catch (const Error& e) {
      std::fprintf(stderr, "vsgrasp-viewer: %s\n", e.what());
      if (index > 0) --index;
    }
  };
  load();
  viewFromSensor(m.current.intrinsics);
  m.showImage(true);
  while (!m.vis->wasStopped()) {
    if (source.live()) ++index, dirty = true;  // live: always the newest frame
    if (dirty) {
      dirty = false;
      load();
      m.showImage(!source.live());
    }
    if (reset_view) reset_view = false, viewFromSensor(m.current.intrinsics);
    if (next_image) next_image = false, ++m.image_index, m.showImage(true);
    m.vis->spinOnce(30);
    if (m.images) m.images->spinOnce(1);
    m.settle();
  }
}

}  // namespace vsgrasp
