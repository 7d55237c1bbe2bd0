// The fatal-signal report (clouds/crash_handler.h): each death test runs in a
// child process that installs the handler and dies; the parent reads what it wrote.
#include <gtest/gtest.h>

#include <signal.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "../test_util.h"
#include "vsgrasp/clouds/crash_handler.h"

using namespace vsgrasp;

namespace {

std::string readReport(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

volatile int g_after_raise = 0;

// Not inlined, and not noreturn (a call as a function's last instruction returns past its
// end, where no symbol is): a frame the symbolised backtrace must name.
__attribute__((noinline)) void vsgraspTestCrashHere(int sig) {
  raise(sig);
  g_after_raise = 1;
}

}  // namespace

// Exported (the test binary links with -rdynamic): the raw backtrace names it too.
extern "C" __attribute__((noinline)) void vsgrasp_test_crash_frame(int sig) {
  vsgraspTestCrashHere(sig);
  g_after_raise = 2;
}

TEST(CrashHandler, SegvWritesSignalThreadAndBacktraceToStderrAndTheReportFileThenDiesOfIt) {
  vsgrasp::test::TempDir tmp;
  const std::string report = (tmp.path() / "run" / "crash.txt").string();  // its folder does not exist yet
  EXPECT_EXIT(
      {
        installCrashHandler("test-crash");
        setCrashReportFile(report);
        vsgrasp_test_crash_frame(SIGSEGV);
      },
      testing::KilledBySignal(SIGSEGV),
      "test-crash: fatal signal 11 SIGSEGV.*\nthread [0-9]+ '.*' \\(the main thread\\)");
  const std::string text = readReport(report);
  EXPECT_NE(text.find("test-crash: fatal signal 11 SIGSEGV (segmentation fault), sent by process"), std::string::npos)
      << text;
  EXPECT_NE(text.find("backtrace, innermost frame first:"), std::string::npos) << text;
  EXPECT_NE(text.find("vsgrasp_test_crash_frame"), std::string::npos) << text;
  EXPECT_NE(text.find("memory map:"), std::string::npos) << text;
}

TEST(CrashHandler, AbortIsReportedAndTheProcessStillDiesOfSigabrt) {
  EXPECT_EXIT(
      {
        installCrashHandler("test-crash");
        std::abort();
      },
      testing::KilledBySignal(SIGABRT), "test-crash: fatal signal 6 SIGABRT \\(abort\\)");
}

TEST(CrashHandler, ReportOfAnotherThreadSaysItIsNotTheMainThread) {
  EXPECT_EXIT(
      {
        installCrashHandler("test-crash");
        std::thread t([] { vsgrasp_test_crash_frame(SIGFPE); });
        t.join();
      },
      testing::KilledBySignal(SIGFPE), "fatal signal 8 SIGFPE.*\nthread [0-9]+ '.*' \\(not the main thread\\)");
}

TEST(CrashHandler, SymbolizeNamesFramesAndKeepsTheReport) {
  vsgrasp::test::TempDir tmp;
  const std::string report = (tmp.path() / "crash.txt").string();
  EXPECT_EXIT(
      {
        installCrashHandler("test-crash");
        setCrashReportFile(report);
        vsgrasp_test_crash_frame(SIGBUS);
      },
      testing::KilledBySignal(SIGBUS), "SIGBUS");
  const std::string raw = readReport(report);
  const std::string sym = symbolizeCrashReport(raw);
  const auto at = sym.find("symbolised backtrace, innermost frame first:\n");
  ASSERT_NE(at, std::string::npos) << sym;
  const std::size_t raw_frames = raw.find("memory map:");
  EXPECT_EQ(sym.substr(0, raw_frames), raw.substr(0, raw_frames)) << "the raw report comes first, unchanged";
  EXPECT_EQ(sym.substr(sym.find("memory map:")), raw.substr(raw_frames)) << "the memory map stays at the end";
  EXPECT_LT(at, sym.find("memory map:")) << "the symbolised frames come before the memory map";
  const std::string frames = sym.substr(at, sym.find("memory map:") - at);
  EXPECT_NE(frames.find("  #0 "), std::string::npos) << frames;
  EXPECT_NE(frames.find("vsgrasp_test_crash_frame"), std::string::npos) << frames;
  // A frame of an anonymous-namespace function (not exported) is named by addr2line from the symbol table.
  EXPECT_NE(frames.find("vsgraspTestCrashHere"), std::string::npos) << frames;
}

TEST(CrashHandler, SymbolizeLeavesTextWithoutABacktraceAlone) {
  EXPECT_EQ(symbolizeCrashReport(""), "");
  EXPECT_EQ(symbolizeCrashReport("no report here\n"), "no report here\n");
  // A frame line it cannot parse stays as it was, numbered.
  const std::string s = symbolizeCrashReport("backtrace, innermost frame first:\n[0x1234]\n");
  EXPECT_NE(s.find("  #0 [0x1234]"), std::string::npos) << s;
}
