// MuJoCo world with headless EGL rendering. Kept in one translation unit: it
// is the only place that includes MuJoCo and EGL headers.
#include "vsgrasp/sim/mujoco_world.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace {

// MuJoCo's default error handler prints "Press Enter to exit" and waits on
// stdin; ours throws, and warnings go to stderr once each.
thread_local std::string last_mujoco_error;
void onMujocoError(const char* msg) {
  last_mujoco_error = msg;
  throw Error(std::string("MuJoCo error: ") + msg);
}
void onMujocoWarning(const char* msg) { std::fprintf(stderr, "MuJoCo warning: %s\n", msg); }

void installHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = onMujocoError;
    mju_user_warning = onMujocoWarning;
  });
}

// One EGL context per process (GL functions are bound once per process).
struct EglContext {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::string error;

  EglContext() {
    auto getPlatformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (getPlatformDisplay) display = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor)) {
      error =
          "cannot initialise an EGL display (Mesa's surfaceless platform; install libegl-mesa0 and libgl1-mesa-dri)";
      return;
    }
    const EGLint attribs[] = {EGL_RED_SIZE,
                              8,
                              EGL_GREEN_SIZE,
                              8,
                              EGL_BLUE_SIZE,
                              8,
                              EGL_ALPHA_SIZE,
                              8,
                              EGL_DEPTH_SIZE,
                              24,
                              EGL_STENCIL_SIZE,
                              8,
                              EGL_COLOR_BUFFER_TYPE,
                              EGL_RGB_BUFFER,
                              EGL_SURFACE_TYPE,
                              EGL_PBUFFER_BIT,
                              EGL_RENDERABLE_TYPE,
                              EGL_OPENGL_BIT,
                              EGL_NONE};
    EGLConfig config;
    EGLint n = 0;
    if (!eglChooseConfig(display, attribs, &config, 1, &n) || n < 1) {
      error = "no EGL configuration with 24-bit depth for desktop OpenGL";
      return;
    }
    eglBindAPI(EGL_OPENGL_API);
    context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT || !eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      error = "cannot create or make current an EGL OpenGL context";
      return;
    }
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  static EglContext& get() {
    static EglContext ctx;
    return ctx;
  }
  // Current only while we render: another GL context (a viewer's GLX window) may share
  // the thread, and a thread can have one current context at a time.
  void makeCurrent() const {
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context))
      throw Error(
          "headless rendering: cannot make the EGL context current (another OpenGL context is current on this thread)");
  }
  void release() const { eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }
};

}  // namespace

struct MujocoWorld::Renderer {
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext context;
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  std::vector<float> depth;
  Renderer(const mjModel* m) {
    EglContext& egl = EglContext::get();
    if (!egl.error.empty()) throw Error("headless rendering: " + egl.error);
    egl.makeCurrent();
    mjv_defaultScene(&scene);
    mjv_defaultCamera(&camera);
    mjv_defaultOption(&option);
    mjr_defaultContext(&context);
    mjv_makeScene(m, &scene, 2000);
    mjr_makeContext(m, &context, mjFONTSCALE_100);
    mjr_setBuffer(mjFB_OFFSCREEN, &context);
    width = m->vis.global.offwidth;
    height = m->vis.global.offheight;
    rgb.resize(std::size_t(width) * height * 3);
    depth.resize(std::size_t(width) * height);
    egl.release();
  }
  ~Renderer() {
    const EglContext& egl = EglContext::get();
    if (eglMakeCurrent(egl.display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl.context))
      mjr_freeContext(&context), egl.release();
    mjv_freeScene(&scene);
  }
};

MujocoWorld::MujocoWorld(const std::string& path) : path_(path) {
  installHandlers();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path + ": no such MJCF file");
  char err[1000] = "";
  try {
    m_ = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
  if (!m_) throw Error(path + ": invalid MJCF: " + std::string(err));
  d_ = mj_makeData(m_);
  mj_forward(m_, d_);
}

MujocoWorld::~MujocoWorld() {
  renderer_.reset();
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

double MujocoWorld::time() const { return d_->time; }
double MujocoWorld::timestep() const { return m_->opt.timestep; }
void MujocoWorld::step(int n) {
  for (int i = 0; i < n; ++i) {
    for (auto& [id, hook] : pre_step_) hook();
    mj_step(m_, d_);
  }
}
int MujocoWorld::addPreStep(std::function<void()> hook) {
  pre_step_.emplace_back(next_hook_, std::move(hook));
  return next_hook_++;
}
void MujocoWorld::removePreStep(int handle) {
  for (auto it = pre_step_.begin(); it != pre_step_.end(); ++it)
    if (it->first == handle) {
      pre_step_.erase(it);
      return;
    }
}
void MujocoWorld::forward() { mj_forward(m_, d_); }

namespace {
int lookup(const mjModel* m, int type, const std::string& name, const char* what, const std::string& file) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw Error(file + ": no " + what + " named '" + name + "'");
  return id;
}
}  // namespace

int MujocoWorld::cameraId(const std::string& n) const { return lookup(m_, mjOBJ_CAMERA, n, "camera", path_); }
int MujocoWorld::bodyId(const std::string& n) const { return lookup(m_, mjOBJ_BODY, n, "body", path_); }
int MujocoWorld::siteId(const std::string& n) const { return lookup(m_, mjOBJ_SITE, n, "site", path_); }
int MujocoWorld::jointId(const std::string& n) const { return lookup(m_, mjOBJ_JOINT, n, "joint", path_); }
int MujocoWorld::actuatorId(const std::string& n) const { return lookup(m_, mjOBJ_ACTUATOR, n, "actuator", path_); }
int MujocoWorld::geomId(const std::string& n) const { return lookup(m_, mjOBJ_GEOM, n, "geom", path_); }

Eigen::Vector3d MujocoWorld::bodyPosition(int b) const {
  const double* p = d_->xpos + 3 * b;
  return {p[0], p[1], p[2]};
}
Eigen::Quaterniond MujocoWorld::bodyOrientation(int b) const {
  const double* q = d_->xquat + 4 * b;
  return {q[0], q[1], q[2], q[3]};
}
int MujocoWorld::bodyParent(int b) const { return m_->body_parentid[b]; }
int MujocoWorld::bodyRoot(int b) const { return m_->body_rootid[b]; }
std::string MujocoWorld::bodyName(int b) const {
  const char* n = mj_id2name(m_, mjOBJ_BODY, b);
  return n ? n : "body " + std::to_string(b);
}
std::vector<int> MujocoWorld::bodiesTouching(int body) const {
  std::vector<int> out;
  for (int i = 0; i < d_->ncon; ++i) {
    const int b1 = m_->geom_bodyid[d_->contact[i].geom1], b2 = m_->geom_bodyid[d_->contact[i].geom2];
    if (b1 == body)
      out.push_back(b2);
    else if (b2 == body)
      out.push_back(b1);
  }
  return out;
}

PinholeIntrinsics MujocoWorld::intrinsics(int cam) const {
  PinholeIntrinsics k;
  k.width = m_->vis.global.offwidth;
  k.height = m_->vis.global.offheight;
  k.fy = (k.height / 2.0) / std::tan(m_->cam_fovy[cam] * M_PI / 360.0);
  k.fx = k.fy;
  // MuJoCo's pixel centres are at +0.5; ours at integers.
  k.cx = k.width / 2.0 - 0.5;
  k.cy = k.height / 2.0 - 0.5;
  k.distortion_model = "none";
  return k;
}

Eigen::Isometry3d MujocoWorld::cameraPose(int cam) const {
  // MuJoCo cameras look along -z with y up; the optical frame has z forward, y down.
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = d_->cam_xmat[9 * cam + 3 * r + c];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R * Eigen::Vector3d(1, -1, -1).asDiagonal();
  T.translation() = Eigen::Vector3d(d_->cam_xpos[3 * cam], d_->cam_xpos[3 * cam + 1], d_->cam_xpos[3 * cam + 2]);
  return T;
}

void MujocoWorld::render(int cam, cv::Mat& bgr, cv::Mat& depth_m) {
  if (!renderer_) renderer_ = std::make_unique<Renderer>(m_);
  Renderer& r = *renderer_;
  r.camera.type = mjCAMERA_FIXED;
  r.camera.fixedcamid = cam;
  const mjrRect viewport = {0, 0, r.width, r.height};
  mjv_updateScene(m_, d_, &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);
  const EglContext& egl = EglContext::get();
  egl.makeCurrent();
  mjr_render(viewport, &r.scene, &r.context);
  mjr_readPixels(r.rgb.data(), r.depth.data(), viewport, &r.context);
  egl.release();
  // Metric depth from the depth buffer: z = n / (1 - d (1 - n / f)).
  const double extent = m_->stat.extent;
  const double n = m_->vis.map.znear * extent, f = m_->vis.map.zfar * extent;
  bgr.create(r.height, r.width, CV_8UC3);
  depth_m.create(r.height, r.width, CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < r.height; ++v) {
    const int src = r.height - 1 - v;  // rows come out bottom-up
    const unsigned char* in = &r.rgb[std::size_t(src) * r.width * 3];
    const float* dz = &r.depth[std::size_t(src) * r.width];
    cv::Vec3b* out = bgr.ptr<cv::Vec3b>(v);
    float* z = depth_m.ptr<float>(v);
    for (int u = 0; u < r.width; ++u) {
      out[u] = cv::Vec3b(in[3 * u + 2], in[3 * u + 1], in[3 * u]);
      const double d = dz[u];
      z[u] = d >= 1.0 ? nan : float(n / (1.0 - d * (1.0 - n / f)));
    }
  }
}

}  // namespace vsgrasp
