#pragma once
// Helpers shared by the test suites.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <functional>
#include <random>
#include <string>

#include "vsgrasp/clouds/camera.h"
#include "vsgrasp/clouds/error.h"

#ifdef VSGRASP_CONFIG_DIR
// The source tree's configs/ folder.
inline const std::string kConfigs = VSGRASP_CONFIG_DIR;
#endif

namespace vsgrasp::test {

// The message of the vsgrasp::Error `f` throws, for matching; a marker if none.
inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no vsgrasp::Error thrown)";
}

// A 160 x 120 pinhole camera for block and fault tests that need no real frame size.
inline PinholeIntrinsics smallCamera() {
  PinholeIntrinsics k;
  k.width = 160, k.height = 120, k.fx = k.fy = 130, k.cx = 79.5, k.cy = 59.5;
  return k;
}

// The gripper basis of a side grasp approaching along the horizontal direction
// `along` (default +x): x_G horizontal across (z x along), z_G back towards the arm
// (-along), y_G = z_G x x_G (down).
inline Eigen::Isometry3d sideGrasp(const Eigen::Vector3d& p, const Eigen::Vector3d& along = Eigen::Vector3d::UnitX()) {
  const Eigen::Vector3d a = Eigen::Vector3d(along.x(), along.y(), 0).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(2) = -a;
  T.linear().col(0) = Eigen::Vector3d::UnitZ().cross(a);
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  T.translation() = p;
  return T;
}

// A fresh, empty folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("vsgrasp-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Path of a file under ../shared/data, or "" (and the test is skipped) when absent.
inline std::string sharedData(const std::string& rel) {
  const std::filesystem::path p = std::filesystem::path(VSGRASP_SHARED_DATA) / rel;
  if (!std::filesystem::exists(p)) return {};
  return p.string();
}

#define VSGRASP_REQUIRE_SHARED(var, rel)                                             \
  const std::string var = ::vsgrasp::test::sharedData(rel);                          \
  if (var.empty()) {                                                                 \
    GTEST_SKIP() << "shared data " << rel << " not found under " VSGRASP_SHARED_DATA \
                 << " (tests using third-party data are skipped)";                   \
  }

// Expects `stmt` to throw vsgrasp::Error whose message contains every needle.
#define EXPECT_ERROR_MENTIONS(stmt, ...)                                                \
  do {                                                                                  \
    try {                                                                               \
      stmt;                                                                             \
      ADD_FAILURE() << "expected vsgrasp::Error from " #stmt;                           \
    } catch (const ::vsgrasp::Error& e) {                                               \
      for (const std::string& needle : std::initializer_list<std::string>{__VA_ARGS__}) \
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)                \
            << "message '" << e.what() << "' lacks '" << needle << "'";                 \
    }                                                                                   \
  } while (0)

}  // namespace vsgrasp::test
