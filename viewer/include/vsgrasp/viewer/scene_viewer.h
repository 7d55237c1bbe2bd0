#pragma once
// SceneViewer: a ViewFrame on pcl::visualization::PCLVisualizer — the
// organised cloud in RGB (plus PCL's field colour handlers on keys 1-9) with
// toggleable overlays, the camera placed at the sensor, screenshots, and the
// interactive loop with pcl_viewer's keys. The PCL/VTK headers stay in the .cpp.
#include <memory>
#include <string>

#include "vsgrasp/viewer/view_frame.h"

namespace vsgrasp {

struct Overlays {
  bool rois = true;     // ROI points, one colour each
  bool boxes = true;    // their metric boxes (yellow wireframe)
  bool object = true;   // the object estimate (orange cylinder)
  bool fingers = true;  // finger spaces E1/E2 (cyan wireframe)
  bool gripper = true;  // gripper estimate, 2-sigma ellipsoid and path (white)
  bool frustum = true;  // the camera frustum (grey)
};
// "all", "none" or a comma list of rois, boxes, object, fingers, gripper,
// frustum. Throws vsgrasp::Error naming an unknown overlay.
Overlays parseOverlays(const std::string& list);

// The colours the overlays are drawn in (RGB, 0-255), for tests and the help text.
struct OverlayColours {
  static constexpr unsigned char roi[6][3] = {{255, 0, 0},   {0, 255, 0},   {0, 0, 255},
                                              {255, 0, 255}, {128, 0, 255}, {0, 128, 0}};
  static constexpr unsigned char box[3] = {255, 255, 0};
  static constexpr unsigned char object[3] = {255, 128, 0};
  static constexpr unsigned char fingers[3] = {0, 255, 255};
  static constexpr unsigned char gripper[3] = {255, 255, 255};
  static constexpr unsigned char frustum[3] = {150, 150, 150};
};

// Throws vsgrasp::Error with advice (xvfb-run) when no X display can be opened.
void requireDisplay();

// The key list `h` prints (pcl_viewer's keys plus ours).
std::string viewerKeyHelp();

class SceneViewer {
 public:
  explicit SceneViewer(const std::string& title);  // calls requireDisplay()
  ~SceneViewer();
  SceneViewer(const SceneViewer&) = delete;
  SceneViewer& operator=(const SceneViewer&) = delete;

  void show(const ViewFrame& f, const Overlays& o);
  // The viewpoint of the sensor: at the optical centre, the image's field of
  // view, window the image's size (so a screenshot lines up with the image).
  void viewFromSensor(const PinholeIntrinsics& k);
  // Renders and writes a PNG atomically. Throws vsgrasp::Error naming the file.
  void screenshot(const std::string& png_path);
  // Interactive: n/p frames, overlay keys, d debug images, q quits.
  void run(ViewSource& source, Overlays o);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
