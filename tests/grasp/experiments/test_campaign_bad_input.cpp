// Mutated campaign results files (issue 18): each is an error naming the file
// and the field, found at once; none makes `vsgrasp report` run without end.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>

#include <unistd.h>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/experiments/campaign.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

const std::string kTable2Results = std::string(VSGRASP_TEST_SOURCE_DIR) + "/grasp/data/table2_results.json";

nlohmann::json fixture() {
  std::ifstream in(kTable2Results);
  return nlohmann::json::parse(in);
}

double secondsOf(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void expectRefused(const nlohmann::json& j, const std::vector<std::string>& needles) {
  SCOPED_TRACE(j.dump().substr(0, 300));
  try {
    campaignFromJson(j, "c/results.json");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.rfind("c/results.json", 0), 0u) << w;
    for (const std::string& n : needles) EXPECT_NE(w.find(n), std::string::npos) << w << " lacks " << n;
  }
}

}  // namespace

// The hang: trials_per_method 2000000000 planned 4e9 trials and compared
// each with every record (missingTrials), so `vsgrasp report` never ended.
TEST(CampaignBadInput, HugeTrialCountIsRefusedAtOnce) {
  nlohmann::json j = fixture();
  j["trials_per_method"] = 2000000000;
  const double s = secondsOf([&] { expectRefused(j, {"trials_per_method 2000000000 outside 1..100000"}); });
  EXPECT_LT(s, 1.0);
  // Not cut to an int without a word: 2^32 + 50 is not 50.
  j["trials_per_method"] = 4294967346ull;
  expectRefused(j, {"trials_per_method 4294967346 outside"});
  j["trials_per_method"] = 0;
  expectRefused(j, {"trials_per_method 0 outside"});
  j["trials_per_method"] = 50.5;
  expectRefused(j, {"'trials_per_method' must be a whole number"});
}

TEST(CampaignBadInput, PlanOverTheLimitIsRefused) {
  nlohmann::json j = fixture();
  j["trials_per_method"] = kMaxTrialsPerMethod;
  j["objects"] = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) j["objects"].push_back("o" + std::to_string(i));
  j["objects"].push_back("water_bottle");
  expectRefused(j, {"trials_per_method x methods x objects = 100000 x 2 x 7", "over 1000000"});
}

TEST(CampaignBadInput, NamesTwiceAndTrialsTwiceAreRefused) {
  nlohmann::json j = fixture();
  j["methods"] = {"vgg", "nvgg", "vgg"};
  expectRefused(j, {"'methods' names an entry twice"});
  j = fixture();
  j["objects"] = {"water_bottle", "water_bottle"};
  expectRefused(j, {"'objects' names an entry twice"});
  j = fixture();
  j["trials"][5] = j["trials"][4];
  expectRefused(j, {"trials[5]", "appears twice"});
}

TEST(CampaignBadInput, IntegersOutOfRangeAreRefused) {
  nlohmann::json j = fixture();
  j["seed"] = -1;
  expectRefused(j, {"'seed' must be a whole number >= 0"});
  j = fixture();
  j["trials"][2]["seed"] = -3;
  expectRefused(j, {"trials[2]", "'seed'"});
  j = fixture();
  j["trials"][2]["index"] = 4294967296ull;
  expectRefused(j, {"trials[2]", "index 4294967296 outside 0..49"});
  j = fixture();
  j["trials"][0]["corrections"] = -1;
  expectRefused(j, {"trials[0]", "corrections -1 outside"});
  j = fixture();
  j["distractors"] = 1e12;
  expectRefused(j, {"'distractors' must be a whole number"});
}

// The largest plan allowed still reports in well under a second per million.
TEST(CampaignBadInput, LargestAllowedPlanReportsQuickly) {
  nlohmann::json j = fixture();
  j["trials_per_method"] = kMaxTrialsPerMethod;
  j["objects"] = {"a", "b", "c", "d", "water_bottle"};
  const CampaignResults r = campaignFromJson(j, "big.json");
  std::string report;
  const double s = secondsOf([&] { report = markdownReport(r); });
  EXPECT_NE(report.find("**Incomplete**: 999900 of 1000000 trials missing"), std::string::npos) << report;
  EXPECT_LT(s, 5.0);
}

// A detect time of 1e300 was cast to int for the histogram's bin (undefined, an
// index far outside the bins on x86).
TEST(CampaignBadInput, HugeTimesPlotWithoutOverflow) {
  nlohmann::json j = fixture();
  j["trials"][0]["detect_time_s"] = 1e300;
  j["trials"][1]["detect_time_s"] = -1e300;
  const CampaignResults r = campaignFromJson(j, "t.json");
  const fs::path dir = fs::temp_directory_path() / ("vsgrasp-campaign-bad-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  EXPECT_NO_THROW(writeCampaignPlots(r, dir.string()));
  EXPECT_TRUE(fs::exists(dir / "convergence_time.png"));
  fs::remove_all(dir);
}

// Found by fuzzing (tests/fuzz/regressions/campaign/): j.value("format", "") threw
// nlohmann's type_error (exit 3, "internal error") for a format that is a number;
// the optional strings (machine, date, version, a trial's error) likewise.
TEST(CampaignBadInput, OptionalStringsOfAnotherTypeAreNamed) {
  nlohmann::json j = fixture();
  j["format"] = 0;
  expectRefused(j, {"not a vsgrasp campaign results file"});
  for (const char* key : {"machine", "date", "version"}) {
    j = fixture();
    j[key] = 7;
    expectRefused(j, {std::string("'") + key + "' has the wrong type"});
  }
  j = fixture();
  j["trials"][3]["error"] = {1, 2};
  expectRefused(j, {"trials[3]", "'error' has the wrong type"});
}

// Bytes after the JSON value were ignored (`in >> j` reads one value).
TEST(CampaignBadInput, TrailingBytesAreNotValidJson) {
  const fs::path dir = fs::temp_directory_path() / ("vsgrasp-campaign-trailing-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "results.json") << fixture().dump() << "]}";
  try {
    loadCampaignResults((dir / "results.json").string());
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}
