// Campaign results (grasp/campaign.h): results.json as `vsgrasp report` and
// `vsgrasp trials merge` read it, then the report's table and summary (the
// plots are left out: PNG encoding would dominate every run).
#include "fuzz_util.h"
#include "vsgrasp/experiments/campaign.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vsgrasp::fuzz::writeScratch("results.json", vsgrasp::fuzz::bytesOf(data, size));
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
    const vsgrasp::CampaignResults r = vsgrasp::loadCampaignResults(path);
    (void)vsgrasp::markdownReport(r);
    (void)vsgrasp::summaryJson(r).dump();
    (void)vsgrasp::mergeCampaignResults({r});  // as `vsgrasp trials` orders them
  });
  return 0;
}
