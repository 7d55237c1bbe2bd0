// Campaign bookkeeping: which trials a shard runs, merging shards, results
// files, the paper's table and the plots. No trial is run here (a stand-in
// trial function gives each seed a fixed outcome); the CLI suite runs real ones.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/experiments/campaign.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

const std::string kFixture = std::string(VSGRASP_TEST_SOURCE_DIR) + "/grasp/data/table2_results.json";

// A deterministic stand-in for a trial: the outcome depends on seed and method only.
TrialRecord fakeTrial(const TrialSpec& s) {
  TrialRecord t;
  t.spec = s;
  const int h = int((s.seed * 2654435761u + int(s.method) * 97) % 7);
  t.outcome = Outcome(h);
  t.time_s = 10 + 0.1 * double(s.seed);
  t.detect_time_s = t.outcome == Outcome::ObjectNotDetected ? -1 : 0.3 * double(s.seed % 9);
  t.final_error_mm = 5 + double(h);
  t.true_final_error_mm = 7 + double(h);
  t.corrections = h;
  t.waits = h % 2;
  t.wall_s = 8;
  if (t.outcome == Outcome::Error) t.error = "camera died";
  return t;
}

CampaignResults run(const CampaignSpec& c, int shard, int shards) {
  CampaignResults r;
  r.spec = c;
  r.shard = std::to_string(shard + 1) + "/" + std::to_string(shards);
  auto plan = planTrials(c, shard, shards);
  std::reverse(plan.begin(), plan.end());  // finishing order differs with parallel jobs
  for (const TrialSpec& s : plan) r.trials.push_back(fakeTrial(s));
  r.wall_s = 100.0 * (shard + 1);
  return r;
}

nlohmann::json trialsOnly(const CampaignResults& r) { return toJson(r)["trials"]; }

std::string tmpDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("vsgrasp_campaign_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d.string();
}

}  // namespace

TEST(Campaign, ShardsPartitionTheTrialsAndMethodsShareSeeds) {
  CampaignSpec c;
  c.objects = {"water_bottle"};
  c.trials = 11;
  c.seed = 40;
  const auto all = planTrials(c);
  ASSERT_EQ(all.size(), 22u);
  for (int shards : {1, 2, 3, 5, 11, 13}) {
    std::set<std::pair<int, int>> seen;
    for (int i = 0; i < shards; ++i) {
      const auto part = planTrials(c, i, shards);
      for (const TrialSpec& t : part) {
        EXPECT_EQ(t.seed, c.seed + std::uint64_t(t.index));
        EXPECT_EQ(t.index % shards, i);
        EXPECT_TRUE(seen.emplace(int(t.method), t.index).second) << "trial in two shards";
      }
    }
    EXPECT_EQ(seen.size(), all.size()) << shards << " shards";
  }
  // Every index runs with every method, on the same seed.
  for (std::size_t i = 0; i < all.size(); i += 2) {
    EXPECT_EQ(all[i].seed, all[i + 1].seed);
    EXPECT_NE(all[i].method, all[i + 1].method);
  }
  EXPECT_THROW(planTrials(c, 2, 2), Error);
  EXPECT_THROW(planTrials(c, -1, 2), Error);
  EXPECT_THROW(planTrials(c, 0, 0), Error);
}

TEST(Campaign, MergedShardsEqualOneRun) {
  CampaignSpec c;
  c.objects = {"water_bottle"};
  c.trials = 9;
  c.model_error_mm = 40;
  const CampaignResults one = mergeCampaignResults({run(c, 0, 1)});
  for (int shards : {2, 3, 4}) {
    std::vector<CampaignResults> parts;
    for (int i = shards - 1; i >= 0; --i) parts.push_back(run(c, i, shards));  // any order
    const CampaignResults merged = mergeCampaignResults(parts);
    EXPECT_EQ(trialsOnly(merged), trialsOnly(one)) << shards << " shards";
    EXPECT_EQ(markdownReport(merged), markdownReport(one));
    EXPECT_TRUE(missingTrials(merged).empty());
    EXPECT_EQ(merged.shard, "merged");
    EXPECT_DOUBLE_EQ(merged.wall_s, 100.0 * shards);  // shards run side by side: the longest
  }
  // A partial merge is allowed and says what is missing.
  const CampaignResults partial = mergeCampaignResults({run(c, 0, 3), run(c, 2, 3)});
  const auto missing = missingTrials(partial);
  ASSERT_EQ(missing.size(), 6u);  // indices 1, 4, 7 x 2 methods
  for (const TrialSpec& t : missing) EXPECT_EQ(t.index % 3, 1);
  EXPECT_NE(markdownReport(partial).find("Incomplete"), std::string::npos);
}

TEST(Campaign, MergeRefusesOverlapsAndOtherCampaigns) {
  CampaignSpec c;
  c.objects = {"water_bottle"};
  c.trials = 4;
  EXPECT_THROW(mergeCampaignResults({run(c, 0, 2), run(c, 0, 2)}), Error);
  CampaignSpec other = c;
  other.model_error_mm = 40;
  try {
    mergeCampaignResults({run(c, 0, 2), run(other, 1, 2)});
    FAIL() << "merged two campaigns";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not of the same campaign"), std::string::npos) << e.what();
  }
  other = c;
  other.seed = 2;
  EXPECT_THROW(mergeCampaignResults({run(c, 0, 2), run(other, 1, 2)}), Error);
  EXPECT_THROW(mergeCampaignResults({}), Error);
}

TEST(Campaign, ResultsFileRoundTripAndBadFiles) {
  CampaignSpec c;
  c.objects = {"water_bottle"};
  c.trials = 5;
  const CampaignResults r = mergeCampaignResults({run(c, 0, 1)});
  const std::string dir = tmpDir("roundtrip");
  const std::string file = dir + "/results.json";
  saveCampaignResults(file, r);
  EXPECT_EQ(toJson(loadCampaignResults(file)), toJson(r));

  auto expectError = [&](const std::string& content, const std::string& mentions) {
    const std::string bad = dir + "/bad.json";
    std::ofstream(bad) << content;
    try {
      loadCampaignResults(bad);
      ADD_FAILURE() << "accepted: " << content.substr(0, 80);
    } catch (const Error& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find("bad.json"), std::string::npos) << w;
      EXPECT_NE(w.find(mentions), std::string::npos) << w;
    }
  };
  const std::string good = toJson(r).dump();
  expectError(good.substr(0, good.size() / 2), "not valid JSON");
  expectError("{}", "not a vsgrasp campaign");
  nlohmann::json j = toJson(r);
  j["trials"][3]["outcome"] = "object eaten";
  expectError(j.dump(), "unknown outcome 'object eaten'");
  j = toJson(r);
  j["trials"][1].erase("detect_time_s");
  expectError(j.dump(), "trials[1]: missing field 'detect_time_s'");
  j = toJson(r);
  j["trials"][0]["index"] = 7;
  expectError(j.dump(), "index 7 outside");
  j = toJson(r);
  j["model_error_mm"] = "forty";
  expectError(j.dump(), "'model_error_mm' has the wrong type");
  EXPECT_THROW(loadCampaignResults(dir + "/nowhere.json"), Error);
  fs::remove_all(dir);
}

TEST(Campaign, ReportOfTheFixedResultsIsThePapersTableII) {
  // tests/grasp/data/table2_results.json holds the counts of the paper's Table II.
  const CampaignResults r = loadCampaignResults(kFixture);
  const std::string md = markdownReport(r);
  const std::string table =
      "| | Result | Count | Frequency |\n"
      "|---|---|---|---|\n"
      "| **NVGG** | **Success** | **24** | **48 %** |\n"
      "| | *Object not touched* | 6 | 12 % |\n"
      "| | *Object touched* | 18 | 36 % |\n"
      "| | **Failure** | **26** | **52 %** |\n"
      "| | *Object not detected* | 3 | 6 % |\n"
      "| | *Grasping failed* | 11 | 22 % |\n"
      "| | *Lifting failed* | 12 | 24 % |\n"
      "| **VGG** | **Success** | **36** | **72 %** |\n"
      "| | *Object not touched* | 27 | 54 % |\n"
      "| | *Object touched* | 9 | 18 % |\n"
      "| | **Failure** | **14** | **28 %** |\n"
      "| | *Gripper lost* | 7 | 14 % |\n"
      "| | *Grasping failed* | 3 | 6 % |\n"
      "| | *Lifting failed* | 4 | 8 % |\n";
  EXPECT_NE(md.find("## Grasping results by method with 40 mm error in the model\n"), std::string::npos) << md;
  EXPECT_NE(md.find(table), std::string::npos) << md;
  // Convergence figures of the fixture, counted by hand from its detect times.
  EXPECT_NE(md.find("| NVGG | 34 % | 36 % | 3.10 s |"), std::string::npos) << md;
  EXPECT_NE(md.find("| VGG | 40 % | 36 % | 2.50 s |"), std::string::npos) << md;
  EXPECT_NE(md.find("NVGG 32.0 mm; VGG 8.0 mm"), std::string::npos) << md;
  EXPECT_EQ(md.find("Incomplete"), std::string::npos);

  const nlohmann::json s = summaryJson(r);
  EXPECT_EQ(s["methods"]["vgg"]["trials"], 50);
  EXPECT_DOUBLE_EQ(s["methods"]["vgg"]["success_rate"].get<double>(), 0.72);
  EXPECT_DOUBLE_EQ(s["methods"]["nvgg"]["not_touched_rate"].get<double>(), 0.12);
  EXPECT_EQ(s["methods"]["nvgg"]["outcomes"]["lifting failed"], 12);
  EXPECT_EQ(s["model_error_mm"], 40.0);
}

TEST(Campaign, ZeroErrorTableHasNoFailureRowsWhenAllSucceed) {
  CampaignSpec c;
  c.objects = {"water_bottle"};
  c.methods = {GraspMethod::VGG};
  c.trials = 4;
  CampaignResults r;
  r.spec = c;
  for (const TrialSpec& s : planTrials(c)) {
    TrialRecord t = fakeTrial(s);
    t.outcome = s.index == 0 ? Outcome::ObjectTouched : Outcome::ObjectNotTouched;
    r.trials.push_back(t);
  }
  const std::string md = markdownReport(r);
  EXPECT_NE(md.find("## Grasping results by method\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| **VGG** | **Success** | **4** | **100 %** |\n| | *Object not touched* | 3 | 75 % |\n"
                    "| | *Object touched* | 1 | 25 % |\n\n"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("Failure"), std::string::npos) << md;
  EXPECT_EQ(md.find("NVGG"), std::string::npos) << md;
}

TEST(Campaign, PlotsShowEachMethodsBars) {
  const CampaignResults r = loadCampaignResults(kFixture);
  const std::string dir = tmpDir("plots");
  writeCampaignPlots(r, dir);
  const cv::Scalar nvgg(40, 140, 255), vgg(200, 110, 30);
  for (const char* name : {"convergence_time.png", "outcomes.png"}) {
    const cv::Mat img = cv::imread(dir + "/" + name);
    ASSERT_FALSE(img.empty()) << name;
    cv::Mat m1, m2;
    cv::inRange(img, nvgg, nvgg, m1);
    cv::inRange(img, vgg, vgg, m2);
    // Bars, not just the legend's 14x12 swatch.
    EXPECT_GT(cv::countNonZero(m1), 2000) << name;
    EXPECT_GT(cv::countNonZero(m2), 2000) << name;
  }
  // The outcome bars are as tall as the frequencies: VGG's "not touched" (54 %) is
  // 4.5 x NVGG's (12 %). Column heights of each colour in the first group.
  const cv::Mat img = cv::imread(dir + "/outcomes.png");
  auto tallest = [&](const cv::Scalar& c) {
    cv::Mat m;
    cv::inRange(img, c, c, m);
    int best = 0;
    for (int x = 70; x < 70 + (img.cols - 100) / 7; ++x) best = std::max(best, cv::countNonZero(m.col(x)));
    return best;
  };
  EXPECT_NEAR(double(tallest(vgg)) / tallest(nvgg), 54.0 / 12.0, 0.15);

  // One method only: none of the other's colour anywhere.
  CampaignResults only = r;
  only.spec.methods = {GraspMethod::VGG};
  only.trials.erase(std::remove_if(only.trials.begin(), only.trials.end(),
                                   [](const TrialRecord& t) { return t.spec.method == GraspMethod::NVGG; }),
                    only.trials.end());
  writeCampaignPlots(only, dir);
  cv::Mat m;
  cv::inRange(cv::imread(dir + "/outcomes.png"), nvgg, nvgg, m);
  EXPECT_EQ(cv::countNonZero(m), 0);
  EXPECT_THROW(writeCampaignPlots(r, dir + "/no/such/folder"), Error);
  fs::remove_all(dir);
}

// --object all: every object in its own trials, the same seeds for each; shards
// merge back keyed by (object, method, index); the report has a row per object.
TEST(Campaign, PerObjectCampaignsShardMergeAndReportByObject) {
  CampaignSpec c;
  c.objects = {"water_bottle"};
  c.objects = {"water_bottle", "soda_can", "mug"};
  c.trials = 4;
  c.world = "paper";
  c.distractors = 2;
  const auto all = planTrials(c);
  ASSERT_EQ(all.size(), 4u * 3u * 2u);
  std::set<std::tuple<std::string, int, int>> seen;
  for (const TrialSpec& t : all) EXPECT_TRUE(seen.emplace(t.object, int(t.method), t.index).second);
  const CampaignResults merged = mergeCampaignResults({run(c, 0, 2), run(c, 1, 2)});
  EXPECT_EQ(merged.trials.size(), all.size());
  EXPECT_TRUE(missingTrials(merged).empty());
  // In (object, method, index) order.
  EXPECT_EQ(merged.trials.front().spec.object, "water_bottle");
  EXPECT_EQ(merged.trials.back().spec.object, "mug");
  // A missing mug trial is told as missing, not hidden by the bottle's trial of the same index.
  CampaignResults partial = merged;
  partial.trials.pop_back();
  ASSERT_EQ(missingTrials(partial).size(), 1u);
  EXPECT_EQ(missingTrials(partial).front().object, "mug");
  // Through the file: objects, world and distractors kept.
  const CampaignResults back = campaignFromJson(toJson(merged), "mem");
  EXPECT_EQ(back.spec.objects, c.objects);
  EXPECT_EQ(back.spec.world, "paper");
  EXPECT_EQ(back.spec.distractors, 2);
  EXPECT_EQ(toJson(back), toJson(merged));
  // A shard of another world, or other distractors, is another campaign.
  CampaignSpec other = c;
  other.world = "harsh";
  EXPECT_THROW(mergeCampaignResults({run(c, 0, 2), run(other, 1, 2)}), Error);
  other = c;
  other.distractors = 0;
  EXPECT_THROW(mergeCampaignResults({run(c, 0, 2), run(other, 1, 2)}), Error);
  const std::string md = markdownReport(merged);
  EXPECT_NE(md.find("world: paper"), std::string::npos);
  EXPECT_NE(md.find("2 distractor(s)"), std::string::npos);
  EXPECT_NE(md.find("By object:"), std::string::npos);
  for (const std::string& o : c.objects) {
    const MethodSummary s = summarize(merged, GraspMethod::VGG, o);
    EXPECT_EQ(s.trials, 4);
    char row[128];
    std::snprintf(row, sizeof row, "| %s | VGG | 4 | %d (", o.c_str(), s.successes);
    EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md;
  }
  EXPECT_EQ(summarize(merged, GraspMethod::VGG).trials, 12);
  const nlohmann::json sj = summaryJson(merged);
  EXPECT_EQ(sj["by_object"]["soda_can"]["vgg"]["trials"], 4);
}

// Results written before worlds and per-object campaigns: one object, the harsh world.
TEST(Campaign, OlderResultsReadAsOneObjectInTheHarshWorld) {
  std::ifstream in(kFixture);
  nlohmann::json j;
  in >> j;
  ASSERT_FALSE(j.contains("objects"));
  ASSERT_FALSE(j.contains("world"));
  const CampaignResults r = campaignFromJson(j, kFixture);
  EXPECT_EQ(r.spec.objects, std::vector<std::string>{j["object"].get<std::string>()});
  EXPECT_EQ(r.spec.world, "harsh");
  EXPECT_EQ(r.spec.distractors, 0);
  for (const TrialRecord& t : r.trials) EXPECT_EQ(t.spec.object, r.spec.objects.front());
  j["trials"][0]["object"] = "teapot";
  EXPECT_THROW(campaignFromJson(j, "x.json"), Error);
}

// Fault injection: the SPEC and the refused commands survive results.json, a campaign of
// other faults does not merge, the report names the SPEC, the watchdog's stops and the
// refusals; a campaign without faults keeps its file, table and plot as they were.
TEST(Campaign, FaultsAndTheWatchdogsStopsAreRecordedAndReported) {
  CampaignSpec c;
  c.objects = {"water_bottle"};
  c.trials = 6;
  c.methods = {GraspMethod::VGG};
  const CampaignResults plain = mergeCampaignResults({run(c, 0, 1)});
  const nlohmann::json plain_json = toJson(plain);
  EXPECT_FALSE(plain_json.contains("faults"));
  for (const auto& t : plain_json["trials"]) EXPECT_FALSE(t.contains("workspace_violations"));
  EXPECT_EQ(markdownReport(plain).find("Safety"), std::string::npos);
  EXPECT_EQ(markdownReport(plain).find("faults"), std::string::npos);

  CampaignSpec f = c;
  f.faults = "drop=0.3:0";
  CampaignResults r = mergeCampaignResults({run(f, 0, 1)});
  r.trials[0].outcome = Outcome::WatchdogStop, r.trials[0].error = "watchdog: no valid frame for 0.51 s";
  r.trials[1].outcome = Outcome::WatchdogStop;
  r.trials[2].workspace_violations = 3;
  const std::string dir = tmpDir("faults");
  saveCampaignResults(dir + "/results.json", r);
  const CampaignResults back = loadCampaignResults(dir + "/results.json");
  EXPECT_EQ(back.spec.faults, "drop=0.3:0");
  EXPECT_EQ(back.trials[2].workspace_violations, 3);
  EXPECT_EQ(back.trials[0].outcome, Outcome::WatchdogStop);
  EXPECT_EQ(toJson(back), toJson(r));
  EXPECT_THROW(mergeCampaignResults({run(c, 0, 2), run(f, 1, 2)}), Error) << "other faults: another campaign";

  const MethodSummary s = summarize(r, GraspMethod::VGG);
  EXPECT_EQ(s.counts[int(Outcome::WatchdogStop)], 2);
  EXPECT_EQ(summaryJson(r)["methods"]["vgg"]["outcomes"]["stopped by watchdog"], 2);
  const std::string md = markdownReport(r);
  EXPECT_NE(md.find("faults injected: `drop=0.3:0`"), std::string::npos) << md;
  EXPECT_NE(md.find("| | *Stopped by watchdog* | 2 | 33 % |"), std::string::npos) << md;
  EXPECT_NE(md.find("Safety: 3 pose command(s) refused as outside the workspace (in 1 trial(s))"), std::string::npos)
      << md;
  EXPECT_NE(md.find("2 trial(s) stopped by the watchdog"), std::string::npos) << md;

  // The outcome plot gets the watchdog's group only when there is one: a plain campaign's stays 860 px wide.
  writeCampaignPlots(plain, dir);
  EXPECT_EQ(cv::imread(dir + "/outcomes.png").cols, 860);
  writeCampaignPlots(r, dir);
  EXPECT_EQ(cv::imread(dir + "/outcomes.png").cols, 960);
  fs::remove_all(dir);
}
