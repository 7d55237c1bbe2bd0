#include "vsgrasp/grasp/grasp_task.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "vsgrasp/clouds/camera_mount.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/drivers/pan_tilt_history.h"
#include "vsgrasp/perception/position_filter.h"

namespace vsgrasp {

GraspConfig loadGraspConfig(const std::string& path) {
  const ConfigNode root = ConfigNode::loadFile(path);
  GraspConfig c;
  c.detection_timeout_s = root.number("detection_timeout_s", 0.1, 3600);
  c.arrival_timeout_s = root.number("arrival_timeout_s", 0.1, 3600);
  const ConfigNode a = root.child("approach");
  c.pre_grasp_distance_m = a.number("pre_grasp_distance_m", 0.0, 0.5);
  c.pre_grasp_height_m = a.number("pre_grasp_height_m", 0.0, 0.5);
  c.palm_clearance_m = a.number("palm_clearance_m", 0.0, 0.1);
  c.grasp_height_fraction = a.number("grasp_height_fraction", 0.05, 0.95);
  a.rejectUnknownKeys();
  const ConfigNode s = root.child("servo");
  c.gain = s.number("gain", 0.01, 1.0);
  c.tolerance_m = s.number("tolerance_m", 0.0005, 0.1);
  c.waypoint_tolerance_m = s.number("waypoint_tolerance_m", 0.0005, 0.2);
  c.max_uncertainty_m = s.number("max_uncertainty_m", 0.001, 1.0);
  c.settle_frames = s.integer("settle_frames", 0, 100);
  c.max_correction_m = s.number("max_correction_m", 0.001, 0.5);
  c.max_corrections = s.integer("max_corrections", 1, 1000);
  s.rejectUnknownKeys();
  const ConfigNode cl = root.child("close");
  c.close_margin_m = cl.number("margin_m", 0.0, 0.05);
  c.close_time_s = cl.number("time_s", 0.05, 30);
  cl.rejectUnknownKeys();
  const ConfigNode l = root.child("lift");
  c.lift_height_m = l.number("height_m", 0.01, 0.5);
  c.lift_success_height_m = l.number("success_height_m", 0.0, 0.5);
  if (c.lift_success_height_m > c.lift_height_m) l.fail("success_height_m", "must not exceed height_m");
  c.lift_hold_s = l.number("hold_s", 0.0, 30);
  l.rejectUnknownKeys();
  const ConfigNode cam = root.child("camera");
  c.camera_focus = cam.flag("focus");
  c.camera_deadband_rad = cam.number("deadband_rad", 0.0, 1.0);
  cam.rejectUnknownKeys();
  root.rejectUnknownKeys();
  return c;
}

const char* toString(GraspMethod m) { return m == GraspMethod::VGG ? "vgg" : "nvgg"; }
GraspMethod parseGraspMethod(const std::string& s) {
  if (s == "vgg" || s == "VGG") return GraspMethod::VGG;
  if (s == "nvgg" || s == "NVGG") return GraspMethod::NVGG;
  throw Error("unknown grasp method '" + s + "' (expected vgg or nvgg)");
}

const char* toString(Outcome o) {
  switch (o) {
    case Outcome::ObjectNotDetected: return "object not detected";
    case Outcome::GripperLost: return "gripper lost";
    case Outcome::GraspingFailed: return "grasping failed";
    case Outcome::LiftingFailed: return "lifting failed";
    case Outcome::ObjectTouched: return "object touched";
    case Outcome::ObjectNotTouched: return "object not touched";
    case Outcome::Error: return "error";
  }
  return "?";
}
Outcome parseOutcome(const std::string& s) {
  for (int i = 0; i < kOutcomes; ++i)
    if (s == toString(Outcome(i))) return Outcome(i);
  throw Error("unknown outcome '" + s + "'");
}
bool isSuccess(Outcome o) { return o == Outcome::ObjectTouched || o == Outcome::ObjectNotTouched; }

const char* toString(Phase p) {
  switch (p) {
    case Phase::Detect: return "detect";
    case Phase::Approach: return "approach";
    case Phase::Close: return "close";
    case Phase::Lift: return "lift";
    case Phase::Done: return "done";
  }
  return "?";
}

Eigen::Isometry3d graspPose(const Eigen::Vector3d& axis_point, double centre_z, double radius_m, const GraspConfig& c,
                            const GripperGeometry& g) {
  Eigen::Vector3d a(axis_point.x(), axis_point.y(), 0);  // approach: from the base towards the object
  if (a.norm() < 1e-6) throw Error("grasp: the object is on the arm's base axis; no approach direction");
  a.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(2) = -a;                                 // z_G from the fingertips back to the wrist
  T.linear().col(0) = Eigen::Vector3d::UnitZ().cross(a);  // x_G across the opening, horizontal
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  // The object's axis lies grasp_depth along the fingers, at the grasp-centre height.
  const Eigen::Vector3d axis_at_height(axis_point.x(), axis_point.y(), centre_z);
  const double depth = std::min(radius_m + c.palm_clearance_m, g.finger_length_m - 0.01);
  T.translation() = axis_at_height - a * depth;
  return T;
}

struct GraspTask::Impl {
  GraspTaskInputs in;
  ObjectDetector detector;
  PositionFilter filter;
  GripperDetector gripper;
  PointKalmanFilter kalman;
  PanTiltGeometry mount_model;  // the model the controller believes, injected error included
  Impl(GraspTaskInputs i, ReferenceDatabase db)
      : in(std::move(i)),
        detector(in.detector, in.object, std::move(db), in.seed),
        filter(in.position_filter),
        gripper(in.gripper, in.robot.gripper),
        kalman(in.gripper),
        mount_model(withModelError(in.robot.pan_tilt, in.model_error_m)) {}
};

GraspTask::GraspTask(GraspTaskInputs inputs, ReferenceDatabase db)
    : impl_(std::make_unique<Impl>(std::move(inputs), std::move(db))) {}
GraspTask::~GraspTask() = default;

namespace {

cv::Mat overlayMask(const cv::Mat& bgr, const cv::Mat& mask, const cv::Scalar& colour) {
  cv::Mat out = bgr.clone();
  out.setTo(colour, mask);
  return out;
}

}  // namespace

GraspResult GraspTask::run(RgbdCamera& camera, Arm& arm, PanTilt& pan_tilt, GraspReferee& referee) {
  Impl& m = *impl_;
  const GraspConfig& c = m.in.config;
  const GripperGeometry& gg = m.in.robot.gripper;
  const Eigen::Vector3d centre_G = graspCentreInGripper(gg);
  const bool vgg = m.in.method == GraspMethod::VGG;
  m.detector.reset();  // every reference equally likely: a new task
  m.filter.clear();
  GraspResult r;
  Phase phase = Phase::Detect;
  referee.onPhase(phase);
  std::optional<double> t0;
  std::vector<Eigen::Isometry3d> waypoints;
  std::size_t waypoint = 0;
  int settle = 0, corrections_here = 0;
  double phase_start = 0;
  bool debug_written = false, lost_debug_written = false, acquired = false;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // VGG: tracked minus the controller's gripper estimate
  double last_seen = 0;                              // VGG: when the fingers were last found
  std::optional<double> lift_rest;
  std::optional<Eigen::Vector3d> object;
  PanTiltHistory mount_history;
  auto finish = [&](Outcome o, double t) {
    r.outcome = o;
    r.time_s = t;
    phase = Phase::Done;
    referee.onPhase(phase);
    return r;
  };
  auto fault = [&](const std::string& what, double t) {
    try {
      arm.stop();
    } catch (...) {
    }
    try {
      pan_tilt.stop();
    } catch (...) {
    }
    r.error = what;
    return finish(Outcome::Error, t);
  };
  for (;;) {
    RgbdFrame f;
    try {
      f = camera.grab();
    } catch (const std::exception& e) {
      return fault("camera '" + camera.name() + "': " + e.what(), t0 ? r.time_s : 0.0);
    }
    if (!t0) t0 = f.stamp_s;
    const double t = f.stamp_s - *t0;
    r.time_s = t;
    // The mount where it was when the frame was exposed (the frame's stamp), not now.
    try {
      mount_history.add(pan_tilt.state());
    } catch (const std::exception& e) {
      return fault("pan-tilt '" + pan_tilt.name() + "': " + e.what(), t);
    }
    const Eigen::Vector2d pt = mount_history.at(f.stamp_s);
    f.T_base_camera = cameraPoseInBase(m.mount_model, pt.x(), pt.y());
    f.pose_known = true;
    referee.onFrame();
    const ArmState as = arm.state();
    if (!as.fault.empty()) return fault("arm: " + as.fault, t);
    StepRecord rec;
    rec.time_s = t;
    rec.phase = phase;
    rec.commanded = as.commanded_pose * centre_G;
    if (object) rec.object = object, rec.object_reliable = true;
    const auto perception0 = std::chrono::steady_clock::now();
    try {
      switch (phase) {
        case Phase::Detect: {
          const FrameDetections d = m.detector.detect(f);
          for (const auto& x : d.detections) m.filter.add(x);
          rec.detections = int(d.detections.size());
          const auto est = m.filter.estimate(f.stamp_s);
          if (est) rec.object = est->position, rec.object_q = est->q, rec.object_reliable = est->reliable;
          if (est && est->reliable) {
            object = est->position;
            r.detect_time_s = t;
            // E(F) is the axis point at mid-height of the visible object: the table is h/2 below.
            const double base_z = object->z() - m.in.object.height_m / 2;
            const double centre_z = base_z + c.grasp_height_fraction * m.in.object.height_m;
            const Eigen::Isometry3d grasp = graspPose(*object, centre_z, m.in.object.diameter_m / 2, c, gg);
            const Eigen::Vector3d back = grasp.linear().col(2);  // towards the wrist
            // Stops every 4 cm from the pre-grasp pose in: short moves keep the arm's error nearly the same.
            const int stops = std::max(1, int(std::ceil(c.pre_grasp_distance_m / 0.04)));
            waypoints.clear();
            if (c.pre_grasp_height_m > 0) {  // come from above: nothing is swept at table height
              Eigen::Isometry3d w = grasp;
              w.translation() += back * c.pre_grasp_distance_m + Eigen::Vector3d(0, 0, c.pre_grasp_height_m);
              waypoints.push_back(w);
            }
            for (int k = stops; k >= 0; --k) {
              Eigen::Isometry3d w = grasp;
              w.translation() += back * (c.pre_grasp_distance_m * k / stops);
              waypoints.push_back(w);
            }
            waypoint = 0;
            corrections_here = settle = 0;
            arm.commandGripper(gg.max_opening_m);
            // Near the base the farthest stops may be out of reach: start at the first reachable one.
            for (;; ++waypoint) {
              try {
                arm.commandPose(waypoints[waypoint]);
                break;
              } catch (const OutOfReach&) {
                if (waypoint + 1 == waypoints.size()) throw;
              }
            }
            m.kalman.reset(waypoints[waypoint] * centre_G, f.stamp_s);
            last_seen = t;
            phase = Phase::Approach;
            phase_start = t;
            referee.onPhase(phase);
            if (on_image) {
              cv::Mat img = f.color.clone();
              const Eigen::Vector3d in_cam = f.T_base_camera.inverse() * *object;
              if (in_cam.z() > 0) {
                const Eigen::Vector2d uv = f.intrinsics.project(in_cam);
                cv::circle(img, cv::Point(int(uv.x()), int(uv.y())), 8, cv::Scalar(0, 0, 255), 2);
              }
              on_image("object_detected", img);
            }
            if (on_snapshot) on_snapshot({"object_detected", f, t, std::nullopt, 0.0});
          } else if (t > c.detection_timeout_s) {
            return finish(Outcome::ObjectNotDetected, t);
          }
          break;
        }
        case Phase::Approach: {
          const Eigen::Vector3d nominal = as.estimated_pose * centre_G;
          Eigen::Vector3d gripper_pos = nominal;
          bool confident = true;
          if (vgg) {
            const auto cloud = frameToCloud(f);
            // The spaces E_i go where the controller believes the gripper is, shifted by the
            // tracked offset: the current one while the track is good, else the last one seen.
            // The model error is constant and the arm's error changes little between stops;
            // without the offset a lost track could only be found again within epsilon of the
            // controller's estimate, which a 40 mm model error alone exceeds.
            if (m.kalman.uncertainty_m() < c.max_uncertainty_m) offset = m.kalman.position() - nominal;
            Eigen::Isometry3d believed = as.estimated_pose;
            believed.translation() += offset;
            // Debug images of the first detection and of the first loss of the track.
            const bool want_debug = on_image && (!debug_written || (acquired && !lost_debug_written));
            GripperDebug debug;
            // Unseen for more than half a second: search with a growing margin.
            const double margin = m.gripper.searchMargin(t - last_seen - 0.5);
            const GripperObservation o =
                m.gripper.detect(cloud, f.intrinsics, f.T_base_camera.inverse() * believed, as.gripper_width_m,
                                 want_debug ? &debug : nullptr, margin);
            m.kalman.predict(f.stamp_s);
            rec.fingers_seen = int(o.fingers[0].detected) + int(o.fingers[1].detected);
            auto writeDebug = [&](const std::string& prefix) {
              for (int i = 0; i < 2; ++i) {
                const FingerSpaceDebug& d = debug.fingers[i];
                const std::string n = prefix + std::to_string(i + 1) + "_";
                cv::Mat proj = f.color.clone();
                cv::rectangle(proj, d.rectangle, cv::Scalar(0, 255, 255), 1);
                on_image(n + "a_projection", overlayMask(proj, d.in_projection, cv::Scalar(255, 0, 255)));
                on_image(n + "b_colour_match", overlayMask(f.color, d.colour_match, cv::Scalar(0, 255, 0)));
                on_image(n + "c_space_check", d.space_check);
                on_image(n + "d_filtered", d.filtered);
              }
            };
            if (o.gripper_in_camera) {
              m.kalman.update(f.T_base_camera * *o.gripper_in_camera);
              acquired = true;
              last_seen = t;
              if (want_debug && !debug_written) {
                debug_written = true, writeDebug("gripper_finger");
                if (on_snapshot) on_snapshot({"gripper_detected", f, t, believed, as.gripper_width_m});
              }
            } else {
              if (want_debug && acquired) {
                lost_debug_written = true, writeDebug("gripper_lost_finger");
                if (on_snapshot) on_snapshot({"gripper_lost", f, t, believed, as.gripper_width_m});
              }
              m.kalman.failure();
              rec.gripper_failure = o.failure;
            }
            gripper_pos = m.kalman.position();
            rec.gripper_cov = m.kalman.positionCovariance();
            confident = m.kalman.uncertainty_m() <= c.max_uncertainty_m;
            rec.perception_ms = o.time_ms;
          }
          rec.gripper = gripper_pos;
          const Eigen::Vector3d target = waypoints[waypoint] * centre_G;
          rec.target = target;
          // Camera focusing: keep the (estimated) gripper in the middle of the image; on a
          // lost track, where the controller believes it is plus the last tracked offset.
          if (c.camera_focus) {
            const Eigen::Vector3d look_at = confident ? gripper_pos : Eigen::Vector3d(nominal + offset);
            const Eigen::Vector3d in_cam = f.T_base_camera.inverse() * look_at;
            if (std::atan2(std::hypot(in_cam.x(), in_cam.y()), in_cam.z()) > c.camera_deadband_rad) {
              const Eigen::Vector2d cmd = panTiltLookingAt(m.mount_model, look_at);
              pan_tilt.command(cmd.x(), cmd.y());
            }
          }
          if (t - phase_start > c.arrival_timeout_s) return finish(Outcome::GripperLost, t);
          if (vgg && !acquired) {
            // Not seen yet: the controller's estimate is all there is; the arm goes on to the
            // first stop and waits there for the fingers to show up.
            rec.waiting = !as.moving;
            break;
          }
          if (!confident) {  // stop and wait for the filter to stabilise
            if (as.moving) arm.stop(), ++r.waits;
            rec.waiting = true;
            settle = 0;
            break;
          }
          if (as.moving) {
            settle = 0;
            break;
          }
          if (vgg && ++settle < c.settle_frames) break;
          settle = 0;
          const Eigen::Vector3d e = target - gripper_pos;
          const bool last = waypoint + 1 == waypoints.size();
          if (e.norm() <= (last ? c.tolerance_m : c.waypoint_tolerance_m) ||
              (!last && corrections_here >= c.max_corrections)) {
            if (last) {
              r.final_error_m = e.norm();
              arm.commandGripper(std::max(0.0, m.in.object.diameter_m - c.close_margin_m));
              phase = Phase::Close;
              phase_start = t;
              referee.onPhase(phase);
            } else {
              // On to the next stop, keeping the correction learnt so far.
              ++waypoint;
              corrections_here = 0;
              Eigen::Isometry3d next = waypoints[waypoint];
              next.translation() += nominal - gripper_pos;
              try {
                arm.commandPose(next);
              } catch (const OutOfReach&) {
                arm.commandPose(waypoints[waypoint]);  // without the correction, or a fault
              }
            }
          } else if (corrections_here < c.max_corrections) {
            Eigen::Vector3d step = c.gain * e;
            if (step.norm() > c.max_correction_m) step *= c.max_correction_m / step.norm();
            // A correction the arm cannot reach is halved, then given up at this stop
            // (at the last one the arrival timeout decides: "gripper lost").
            bool sent = false;
            for (int attempt = 0; attempt < 3 && !sent; ++attempt, step *= 0.5) {
              Eigen::Isometry3d corrected = as.commanded_pose;
              corrected.translation() += step;
              try {
                arm.commandPose(corrected);
                sent = true;
              } catch (const OutOfReach&) {
                ++r.unreachable;
              }
            }
            if (sent)
              ++r.corrections, ++corrections_here;
            else
              corrections_here = c.max_corrections;
          }
          break;
        }
        case Phase::Close: {
          if (t - phase_start < c.close_time_s) break;
          if (referee.objectKnockedOver() || !referee.heldByBothFingers())
            return finish(Outcome::GraspingFailed, t);
          Eigen::Isometry3d up = as.commanded_pose;
          up.translation().z() += c.lift_height_m;
          arm.commandPose(up);
          phase = Phase::Lift;
          phase_start = t;
          referee.onPhase(phase);
          break;
        }
        case Phase::Lift: {
          if (as.moving && t - phase_start < 20) break;
          if (!lift_rest) lift_rest = t;
          if (t - *lift_rest < c.lift_hold_s) break;
          const bool lifted = referee.objectRise_m() >= c.lift_success_height_m && referee.heldByBothFingers();
          if (!lifted) return finish(Outcome::LiftingFailed, t);
          return finish(referee.touchedBeforeClosing() ? Outcome::ObjectTouched : Outcome::ObjectNotTouched, t);
        }
        case Phase::Done:
          return r;
      }
    } catch (const Error& e) {
      // A failed arm command (out of reach, driver fault) or bad perception input: stop, say
      // why. Arm errors name the arm themselves.
      return fault(e.what(), t);
    } catch (const std::exception& e) {  // cv::Exception, std::system_error, std::bad_alloc, ...
      return fault(std::string("unexpected ") + e.what(), t);
    } catch (...) {
      return fault("unknown exception", t);
    }
    if (phase == Phase::Detect) rec.perception_ms = msSince(perception0);
    if (on_step) on_step(rec);
  }
}

}  // namespace vsgrasp
