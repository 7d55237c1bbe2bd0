// The D4xx-like active stereo depth model (drivers/depth_sensor_model.h) and
// the simulation's use of it (sensor.model, the wood-grain table scene).
#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "../../test_util.h"
#include "box_scene.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/sim/depth_sensor_model.h"
#include "vsgrasp/sim/sim_assets.h"
#include "vsgrasp/sim/sim_cell.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {

struct Stats {
  double mean = 0, sd = 0;
  int n = 0;
};
Stats stats(const cv::Mat& depth, cv::Rect roi) {
  Stats s;
  double sum = 0, sum2 = 0;
  for (int v = roi.y; v < roi.y + roi.height; ++v)
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      const float z = depth.at<float>(v, u);
      if (!std::isfinite(z)) continue;
      sum += z, sum2 += double(z) * z, ++s.n;
    }
  s.mean = sum / s.n;
  s.sd = std::sqrt(std::max(0.0, sum2 / s.n - s.mean * s.mean));
  return s;
}

using test::boxBeforeWall;
using test::boxCamera;

std::string simYamlWith(const std::string& from, const std::string& to) {
  std::ifstream in(kConfigs + "/sim.yaml");
  std::string t((std::istreambuf_iterator<char>(in)), {});
  const auto at = t.find(from);
  if (at == std::string::npos)
    ADD_FAILURE() << "sim.yaml has no '" << from << "'";
  else
    t.replace(at, from.size(), to);
  return t;
}
}  // namespace

TEST(ActiveStereo, DepthNoiseFollowsTheStereoLawAtTwoDepths) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  const ActiveStereoParams p;  // the defaults, correlated offset included
  const double fb = k.fx * p.baseline_m;
  std::mt19937_64 rng(5);
  for (double z : {0.8, 1.6}) {
    cv::Mat wall(k.height, k.width, CV_32FC1, cv::Scalar(z));
    applyActiveStereoModel(wall, cv::Mat(), k, p, rng);
    // sigma_z = z^2 sigma_d / (f b), sigma_d^2 = white^2 + correlated^2 + step^2 / 12.
    const double step = 1 / p.subpixel;
    const double sigma_d =
        std::sqrt(std::pow(p.disparity_noise_px, 2) + std::pow(p.correlated_noise_px, 2) + step * step / 12);
    const double law = z * z * sigma_d / fb;
    const Stats s = stats(wall, cv::Rect(0, 0, k.width, k.height));
    EXPECT_GT(s.n, k.width * k.height / 2) << "at " << z << " m";
    EXPECT_NEAR(s.sd, law, 0.2 * law) << "at " << z << " m";
    EXPECT_NEAR(s.mean, z, 0.2 * law) << "at " << z << " m";
  }
}

TEST(ActiveStereo, DepthLiesOnTheQuantisedDisparityGrid) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  const ActiveStereoParams p;
  const double fb = k.fx * p.baseline_m;
  SyntheticScene s = boxBeforeWall();
  cv::Mat d = s.render(k, boxCamera()).depth;
  std::mt19937_64 rng(2);
  applyActiveStereoModel(d, cv::Mat(), k, p, rng);
  int n = 0, off = 0;
  for (int v = 0; v < d.rows; v += 3)
    for (int u = 0; u < d.cols; u += 3) {
      const float z = d.at<float>(v, u);
      if (!std::isfinite(z)) continue;
      const double steps = fb / z * p.subpixel;
      off += std::abs(steps - std::round(steps)) > 1e-3;
      ++n;
    }
  EXPECT_GT(n, 10000);
  EXPECT_EQ(off, 0) << "of " << n;
  // Without noise a wall at 1.1 m reads the depth of the nearest disparity step (1.0995 m).
  ActiveStereoParams exact = p;
  exact.disparity_noise_px = exact.correlated_noise_px = 0;
  cv::Mat wall(4, 80, CV_32FC1, cv::Scalar(1.1));
  applyActiveStereoModel(wall, cv::Mat(), k, exact, rng);
  const double expected = fb / (std::round(fb / 1.1 * exact.subpixel) / exact.subpixel);
  EXPECT_NEAR(wall.at<float>(2, 60), expected, 1e-6);
  EXPECT_GT(std::abs(wall.at<float>(2, 60) - 1.1), 1e-4) << "1.1 m happens to be on the grid";
}

TEST(ActiveStereo, OcclusionHoleLiesLeftOfTheBoxWithTheDisparityDifferenceAsWidth) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  const ActiveStereoParams p;
  SyntheticScene s = boxBeforeWall();
  const RgbdFrame f = s.render(k, boxCamera());
  cv::Mat d = f.depth.clone();
  std::mt19937_64 rng(1);
  applyActiveStereoModel(d, f.color, k, p, rng);
  const int v = 240;
  int left = -1, right = -1;  // first and last box column in the perfect image
  for (int u = 0; u < k.width; ++u)
    if (f.depth.at<float>(v, u) < 1.5f) right = u, left = left < 0 ? u : left;
  ASSERT_GT(left, 60);
  ASSERT_LT(right, k.width - 20);
  const double band = k.fx * p.baseline_m * (1 / 0.95 - 1 / 2.0);  // 14.5 px
  int missing = 0;
  for (int u = left - 1; u > 0 && std::isnan(d.at<float>(v, u)); --u) ++missing;
  EXPECT_NEAR(missing, band, 1.5);
  EXPECT_TRUE(std::isfinite(d.at<float>(v, left - int(band) - 3)));  // the wall beyond the hole
  // The box keeps its depth, and right of it (towards the right camera) nothing is missing.
  EXPECT_NEAR(d.at<float>(v, left + 2), 0.95, 0.01);
  for (int u = right + 1; u < right + 30; ++u) EXPECT_TRUE(std::isfinite(d.at<float>(v, u))) << u;
  // The left border: columns whose match would fall off the right image (u < f b / z).
  const int border = int(std::floor(k.fx * p.baseline_m / 2.0));
  EXPECT_TRUE(std::isnan(d.at<float>(100, border - 2)));
  EXPECT_TRUE(std::isfinite(d.at<float>(100, border + 2)));
  // Holes off: the band has depth.
  ActiveStereoParams no_holes = p;
  no_holes.holes = false;
  cv::Mat e = f.depth.clone();
  applyActiveStereoModel(e, f.color, k, no_holes, rng);
  EXPECT_TRUE(std::isfinite(e.at<float>(v, left - 8)));
  EXPECT_TRUE(std::isfinite(e.at<float>(100, 0)));
}

TEST(ActiveStereo, EdgeFatteningExtendsTheForegroundByHalfTheWindow) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  SyntheticScene s = boxBeforeWall();
  const RgbdFrame f = s.render(k, boxCamera());
  const int v = 240, u_mid = 320;
  int right = -1, top = -1;  // last box column on row v, first box row on column u_mid
  for (int u = 0; u < k.width; ++u)
    if (f.depth.at<float>(v, u) < 1.5f) right = u;
  for (int r = k.height - 1; r >= 0; --r)
    if (f.depth.at<float>(r, u_mid) < 1.5f) top = r;
  ASSERT_GT(right, 0);
  ASSERT_GT(top, 0);
  for (int window : {7, 11, 1}) {
    ActiveStereoParams p;
    p.window_px = window;
    cv::Mat d = f.depth.clone();
    std::mt19937_64 rng(3);
    applyActiveStereoModel(d, f.color, k, p, rng);
    int wider = 0, taller = 0;  // foreground depth beyond the true edge
    for (int u = right + 1; u < k.width && d.at<float>(v, u) < 1.5f; ++u) ++wider;
    for (int r = top - 1; r >= 0 && d.at<float>(r, u_mid) < 1.5f; --r) ++taller;
    EXPECT_EQ(wider, p.fatteningBandPx()) << "window " << window;
    EXPECT_EQ(taller, p.fatteningBandPx()) << "window " << window;
    EXPECT_EQ(p.fatteningBandPx(), window / 2);
    // A fattened pixel has the foreground's depth, not a blend.
    if (wider > 0) {
      EXPECT_NEAR(d.at<float>(v, right + wider), 0.95, 0.01);
    }
  }
}

TEST(ActiveStereo, LowTextureSurfacesAreNoisier) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  ActiveStereoParams p;
  p.correlated_noise_px = 0;
  p.low_texture_gain = 3.0;  // a clear gap to measure
  const Eigen::Isometry3d cam = lookAt({0, 0, 0}, {1, 0, 0});
  SyntheticScene blank, textured;
  blank.planes.push_back({{1.2, 0, 0}, {-1, 0, 0}, {}});
  textured.planes.push_back({{1.2, 0, 0}, {-1, 0, 0}, {}});
  textured.planes[0].material.texture = makeWoodTexture(3);
  textured.planes[0].material.texture_size_m = {0.15, 0.15};
  const double fb = k.fx * p.baseline_m, nominal = 1.2 * 1.2 * p.disparity_noise_px / fb;
  std::mt19937_64 rng(4);
  const cv::Rect centre(200, 120, 240, 240);
  RgbdFrame a = blank.render(k, cam), b = textured.render(k, cam);
  applyActiveStereoModel(a.depth, a.color, k, p, rng);
  applyActiveStereoModel(b.depth, b.color, k, p, rng);
  const double sd_blank = stats(a.depth, centre).sd, sd_wood = stats(b.depth, centre).sd;
  // Blank: the projector's dots only, low_texture_gain times the nominal noise.
  EXPECT_NEAR(sd_blank, p.low_texture_gain * nominal, 0.2 * p.low_texture_gain * nominal);
  // The wood grain gives the matcher texture: much closer to the nominal noise.
  EXPECT_LT(sd_wood, 0.7 * sd_blank);
  EXPECT_GT(sd_wood, 0.8 * nominal);
}

TEST(ActiveStereo, BadParametersNameTheField) {
  const std::string good =
      "min_range_m: 0.25\nmax_range_m: 4.0\nbaseline_m: 0.05\nsubpixel: 32\ndisparity_noise_px: 0.08\n"
      "low_texture_gain: 1.5\ntexture_ref_grey_per_px: 6\ncorrelated_noise_px: 0.03\ncorrelation_length_px: 24\n"
      "window_px: 7\njump_disparity_px: 1.0\nholes: true\nquantise: true\n";
  EXPECT_NO_THROW(parseActiveStereoParams(ConfigNode::parse(good, "stereo.yaml")));
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return ConfigNode::parse(t, "stereo.yaml");
  };
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("window_px: 7", "window_px: 8")), "stereo.yaml", "window_px",
                        "odd");
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("window_px: 7", "window_px: 33")), "window_px");
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("disparity_noise_px: 0.08", "disparity_noise_px: -0.1")),
                        "disparity_noise_px");
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("low_texture_gain: 1.5", "low_texture_gain: 0.5")),
                        "low_texture_gain");
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("max_range_m: 4.0", "max_range_m: 0.1")), "max_range_m");
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("baseline_m: 0.05", "baseline_m: zero")), "baseline_m");
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("holes: true", "holes: true\nhole: true")), "hole");
  EXPECT_ERROR_MENTIONS(parseActiveStereoParams(with("subpixel: 32\n", "")), "subpixel");
  // Set in code, caught before use.
  ActiveStereoParams p;
  p.window_px = 4;
  cv::Mat d(8, 8, CV_32FC1, cv::Scalar(1.0));
  std::mt19937_64 rng(1);
  EXPECT_ERROR_MENTIONS(applyActiveStereoModel(d, cv::Mat(), kinectDefaultIntrinsics(), p, rng), "window_px");
  p = ActiveStereoParams();
  EXPECT_ERROR_MENTIONS(applyActiveStereoModel(d, cv::Mat(3, 3, CV_8UC3), kinectDefaultIntrinsics(), p, rng),
                        "colour image");
  EXPECT_ERROR_MENTIONS(parseDepthSensorKind("lidar"), "lidar", "active_stereo");
  EXPECT_EQ(parseDepthSensorKind("d4xx"), DepthSensorKind::active_stereo);
  EXPECT_EQ(parseDepthSensorKind("xtion"), DepthSensorKind::structured_light);
}

TEST(ActiveStereo, SimYamlSelectsTheModelAndNamesBadFields) {
  const SimConfig c = loadSimConfig(kConfigs);
  EXPECT_EQ(c.sensor_model, DepthSensorKind::structured_light) << "the default stays the paper's Xtion";
  EXPECT_DOUBLE_EQ(c.active_stereo.baseline_m, 0.050);
  EXPECT_DOUBLE_EQ(c.active_stereo.subpixel, 32);
  EXPECT_DOUBLE_EQ(c.sensor.baseline_m, 0.075);
  const std::vector<std::pair<std::pair<std::string, std::string>, std::string>> cases = {
      {{"model: structured_light", "model: lidar"}, "sensor.model"},
      {{"model: structured_light", "model: active_stereo"}, ""},
      {{"    window_px: 7 ", "    window_px: 6 "}, "sensor.active_stereo.window_px"},
      {{"    disparity_noise_px: 0.08", "    disparity_noise_px: 20"}, "sensor.active_stereo.disparity_noise_px"},
      {{"    baseline_m: 0.050", "    baseline_m: -0.05"}, "sensor.active_stereo.baseline_m"},
      {{"    baseline_m: 0.075", "    baseline_m: 5"}, "sensor.structured_light.baseline_m"},
  };
  for (const auto& [edit, field] : cases) {
    TempDir dir;
    std::ofstream(dir / "sim.yaml") << simYamlWith(edit.first, edit.second);
    std::filesystem::copy(kConfigs + "/worlds", dir / "worlds");          // sim.yaml's world (harsh by default)
    std::filesystem::copy(kConfigs + "/robot.yaml", dir / "robot.yaml");  // the simulated gripper
    if (field.empty()) {
      EXPECT_EQ(loadSimConfig(dir.path().string()).sensor_model, DepthSensorKind::active_stereo);
      continue;
    }
    EXPECT_ERROR_MENTIONS(loadSimConfig(dir.path().string()), "sim.yaml", field);
  }
}

TEST(ActiveStereo, WoodTextureIsDeterministicTiledAndTextured) {
  const cv::Mat a = makeWoodTexture(17), b = makeWoodTexture(17), c = makeWoodTexture(18);
  ASSERT_EQ(a.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
  // Tiles: the step across the wrap is like a step inside the image.
  cv::Mat g;
  cv::cvtColor(a, g, cv::COLOR_BGR2GRAY);
  g.convertTo(g, CV_32FC1);
  double inside = 0, wrap_x = 0, wrap_y = 0;
  for (int i = 0; i < g.rows; ++i) {
    inside += std::abs(g.at<float>(i, 100) - g.at<float>(i, 101)) + std::abs(g.at<float>(100, i) - g.at<float>(101, i));
    wrap_x += std::abs(g.at<float>(i, g.cols - 1) - g.at<float>(i, 0));
    wrap_y += std::abs(g.at<float>(g.rows - 1, i) - g.at<float>(0, i));
  }
  EXPECT_LT(wrap_x, 2.5 * inside / 2);
  EXPECT_LT(wrap_y, 2.5 * inside / 2);
  // Contrast enough for the stereo model to count it as textured (RMS gradient, grey levels/px).
  cv::Mat gx, gy;
  cv::Sobel(g, gx, CV_32FC1, 1, 0, 3, 1.0 / 8);
  cv::Sobel(g, gy, CV_32FC1, 0, 1, 3, 1.0 / 8);
  const double rms = std::sqrt(cv::mean(gx.mul(gx) + gy.mul(gy))[0]);
  EXPECT_GT(rms, ActiveStereoParams().texture_ref_grey_per_px / 2) << rms;
}

TEST(SimActiveStereo, WoodTableSceneWithThreeObjectsRendersThroughTheStereoModel) {
  SimConfig cfg = loadSimConfig(kConfigs);
  cfg.scene_path = kConfigs + "/sim/d4xx_table_scene.xml";
  cfg.sensor_model = DepthSensorKind::active_stereo;
  SimCell cell(cfg, loadObjectCatalog(kConfigs + "/objects.yaml"), 7);
  const std::vector<std::string> names{"water_bottle", "soda_can", "coffee_can"};
  const std::vector<Eigen::Vector3d> at = cell.placeObjects(names);
  ASSERT_EQ(at.size(), 3u);
  const ObjectCatalog cat = loadObjectCatalog(kConfigs + "/objects.yaml");
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE((at[i].head<2>() - cfg.placement_centre_m).norm(), cfg.placement_diameter_m / 2 + 1e-9);
    for (int j = 0; j < i; ++j)
      EXPECT_GE((at[i] - at[j]).head<2>().norm(),
                (cat.find(names[i]).diameter_m + cat.find(names[j]).diameter_m) / 2 + SimCell::kPlacementGapM);
  }
  EXPECT_ERROR_MENTIONS(cell.placeObjects({"soda_can", "soda_can"}), "soda_can", "twice");
  cell.placeObjects(names);
  cell.world().step(50);
  const RgbdFrame clean = cell.grab(false), f = cell.grab(true);
  SimCamera camera(cell);
  EXPECT_NE(camera.name().find("D4xx"), std::string::npos);
  int valid = 0, border_valid = 0, border = 0;
  double err = 0;
  int compared = 0;
  const double fb = f.intrinsics.fx * cfg.active_stereo.baseline_m;
  for (int v = 0; v < f.depth.rows; ++v)
    for (int u = 0; u < f.depth.cols; ++u) {
      const float z = f.depth.at<float>(v, u), z0 = clean.depth.at<float>(v, u);
      valid += std::isfinite(z);
      if (std::isfinite(z0) && u < fb / z0 - 1) ++border, border_valid += std::isfinite(z);
      if (std::isfinite(z) && std::isfinite(z0) && std::abs(z - z0) < 0.05)
        err += std::pow((z - z0) / (z0 * z0), 2), ++compared;
    }
  EXPECT_GT(valid, f.depth.total() * 6 / 10);
  EXPECT_GT(border, 1000);
  EXPECT_EQ(border_valid, 0) << "the left border band has no depth";
  // (z - z0) / z0^2 = sigma_d / (f b): between the nominal and the blank-surface noise.
  const double sigma_d = std::sqrt(err / compared) * fb;
  EXPECT_GT(sigma_d, 0.8 * cfg.active_stereo.disparity_noise_px);
  EXPECT_LT(sigma_d, 1.2 * cfg.active_stereo.low_texture_gain *
                         std::hypot(cfg.active_stereo.disparity_noise_px, cfg.active_stereo.correlated_noise_px));
}

TEST(SimActiveStereo, TheWoodGrainLowersTheTablesDisparityNoise) {
  // Same cell, seed and objects; only the table top differs. sigma_d from the
  // residual on the table in front of the objects: (z - z0) f b / z0^2.
  auto tableSigmaD = [](const std::string& scene) {
    SimConfig cfg = loadSimConfig(kConfigs);
    cfg.scene_path = kConfigs + "/sim/" + scene;
    cfg.sensor_model = DepthSensorKind::active_stereo;
    SimCell cell(cfg, loadObjectCatalog(kConfigs + "/objects.yaml"), 3);
    cell.placeObject("soda_can");
    const RgbdFrame clean = cell.grab(false), f = cell.grab(true);
    const double fb = f.intrinsics.fx * cfg.active_stereo.baseline_m;
    double sum = 0;
    int n = 0;
    for (int v = 400; v < 470; ++v)
      for (int u = 200; u < 440; ++u) {
        const float z = f.depth.at<float>(v, u), z0 = clean.depth.at<float>(v, u);
        if (!std::isfinite(z) || !std::isfinite(z0) || std::abs(z - z0) > 0.05) continue;
        sum += std::pow((z - z0) * fb / (z0 * z0), 2), ++n;
      }
    EXPECT_GT(n, 10000) << scene;
    return std::sqrt(sum / std::max(n, 1));
  };
  const double plain = tableSigmaD("grasp_scene.xml"), wood = tableSigmaD("d4xx_table_scene.xml");
  const ActiveStereoParams p = loadSimConfig(kConfigs).active_stereo;
  // Plain (barely textured): near the projector-only noise; wood: near the nominal.
  EXPECT_NEAR(plain, std::hypot(p.low_texture_gain * p.disparity_noise_px, p.correlated_noise_px), 0.02);
  EXPECT_LT(wood, 0.92 * plain);  // ~0.10 vs ~0.12 px: the grain's gradient is near texture_ref
  EXPECT_GT(wood, 0.9 * std::hypot(p.disparity_noise_px, p.correlated_noise_px));
}

TEST(SimActiveStereo, DefaultCellStillUsesTheXtionModel) {
  SimCell a(loadSimConfig(kConfigs), loadObjectCatalog(kConfigs + "/objects.yaml"), 11);
  a.placeObject("mug");
  SimCamera camera(a);
  EXPECT_NE(camera.name().find("Xtion"), std::string::npos);
  // Xtion: no stereo left border band.
  const RgbdFrame f = a.grab(true);
  int left_valid = 0;
  for (int v = 0; v < f.depth.rows; ++v) left_valid += std::isfinite(f.depth.at<float>(v, 2));
  EXPECT_GT(left_valid, f.depth.rows / 2);
}
