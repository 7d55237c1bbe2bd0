// The campaigns' process pool (grasp/experiments/process_pool.h) on /bin/sh children.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/experiments/process_pool.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

fs::path poolTmp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("vsgrasp_pool_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurpLog(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ChildProcess shell(const std::string& script, const fs::path& log, double timeout_s = 0) {
  ChildProcess c;
  c.argv = {"/bin/sh", "-c", script};
  c.log = log.string();
  c.timeout_s = timeout_s;
  return c;
}

}  // namespace

TEST(ProcessPool, EveryChildRunsOnceWithItsExitCodeAndLog) {
  const fs::path d = poolTmp("codes");
  std::vector<ChildProcess> kids;
  for (int i = 0; i < 5; ++i)
    kids.push_back(shell("echo out" + std::to_string(i) + "; echo err >&2; exit " + std::to_string(i),
                         d / (std::to_string(i) + ".log")));
  std::vector<int> codes(5, -99);
  int calls = 0;
  ASSERT_TRUE(runChildProcesses(kids, 2, [&](std::size_t i, const ChildExit& e) {
    codes[i] = e.exit_code;
    ++calls;
    EXPECT_EQ(e.signal, 0);
    EXPECT_FALSE(e.timed_out);
  }));
  EXPECT_EQ(calls, 5);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(codes[i], i);
    EXPECT_EQ(slurpLog(d / (std::to_string(i) + ".log")), "out" + std::to_string(i) + "\nerr\n");  // stderr too
  }
  fs::remove_all(d);
}

TEST(ProcessPool, RunsAtMostJobsAtOnce) {
  const fs::path d = poolTmp("jobs");
  // Each child holds a lock file while it runs; one finding more than `jobs` of them records it.
  std::vector<ChildProcess> kids;
  for (int i = 0; i < 6; ++i)
    kids.push_back(shell("touch " + (d / ("run" + std::to_string(i))).string() + "; n=$(ls " + d.string() +
                             " | grep -c '^run'); [ $n -gt 2 ] && touch " + (d / "over").string() + "; sleep 0.3; rm " +
                             (d / ("run" + std::to_string(i))).string(),
                         d / ("log" + std::to_string(i))));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(runChildProcesses(kids, 2, {}));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(fs::exists(d / "over"));
  EXPECT_GE(wall, 0.85);  // 6 children of 0.3 s, 2 at a time: 3 rounds
  fs::remove_all(d);
}

TEST(ProcessPool, ATimedOutChildIsKilledAndSaysSo) {
  const fs::path d = poolTmp("timeout");
  ChildExit got;
  ASSERT_TRUE(
      runChildProcesses({shell("sleep 30", d / "log", 0.3)}, 1, [&](std::size_t, const ChildExit& e) { got = e; }));
  EXPECT_TRUE(got.timed_out);
  EXPECT_EQ(got.signal, 9);
  EXPECT_EQ(got.exit_code, -1);
  EXPECT_LT(got.wall_s, 5.0);
  fs::remove_all(d);
}

TEST(ProcessPool, AProgramThatCannotStartIsNamed) {
  const fs::path d = poolTmp("missing");
  ChildProcess c;
  c.argv = {"/nonexistent/vsgrasp"};
  c.log = (d / "log").string();
  try {
    runChildProcesses({c}, 1, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/vsgrasp"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}
