// Run-time plumbing: dlopen'ed modules and the heap tuning of main().
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "../test_util.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/heap_tuning.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/module_loader.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

using vsgrasp::test::errorOf;

}  // namespace

TEST(Modules, MissingModuleNamesTheFileAndWhereItLooked) {
  const std::string msg = errorOf([] { loadModule("vsgrasp_no_such_module.so", "entry"); });
  EXPECT_NE(msg.find("vsgrasp_no_such_module.so: module not found"), std::string::npos) << msg;
  const std::string exe_dir = fs::read_symlink("/proc/self/exe").parent_path().string();
  EXPECT_NE(msg.find(exe_dir + "/vsgrasp_no_such_module.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("lib/vsgrasp/vsgrasp_no_such_module.so"), std::string::npos) << msg;
}

// Sets an environment variable for one scope and restores what was there.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~ScopedEnv() { old_.empty() ? unsetenv(name_) : setenv(name_, old_.c_str(), 1); }

 private:
  const char* name_;
  std::string old_;
};

TEST(Modules, EnvironmentFolderIsSearchedFirst) {
  const fs::path dir = fs::temp_directory_path() / ("vsgrasp_modules_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const ScopedEnv env("VSGRASP_MODULE_DIR", dir.c_str());
  const std::string missing = errorOf([] { loadModule("vsgrasp_no_such_module_env.so", "entry"); });
  EXPECT_NE(missing.find("looked for " + (dir / "vsgrasp_no_such_module_env.so").string() + ", "), std::string::npos)
      << missing;
  std::ofstream(dir / "vsgrasp_test_env_bogus.so") << std::string(4096, 'x');
  const std::string bad = errorOf([] { loadModule("vsgrasp_test_env_bogus.so", "entry"); });
  fs::remove_all(dir);
  EXPECT_NE(bad.find((dir / "vsgrasp_test_env_bogus.so").string() + ": cannot load module: "), std::string::npos)
      << bad;
}

TEST(Config, DefaultConfigDirIsRelativeToTheExecutable) {
  // The build tree mirrors an install prefix: build/share/vsgrasp/configs links the source configs/.
  const ScopedEnv unset("VSGRASP_CONFIG_DIR", nullptr);
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe").parent_path();
  const std::string dir = defaultConfigDir();
  EXPECT_EQ(dir, (exe_dir / ".." / "share" / "vsgrasp" / "configs").lexically_normal().string());
  EXPECT_TRUE(fs::is_regular_file(fs::path(dir) / "perception.yaml")) << dir;
}

TEST(Config, DefaultConfigDirFollowsTheEnvironmentAndRejectsAMissingFolder) {
  const fs::path tmp = fs::temp_directory_path();
  {
    const ScopedEnv env("VSGRASP_CONFIG_DIR", tmp.c_str());
    EXPECT_EQ(defaultConfigDir(), tmp.string());
  }
  const std::string missing = (tmp / ("vsgrasp_no_configs_" + std::to_string(getpid()))).string();
  const ScopedEnv env("VSGRASP_CONFIG_DIR", missing.c_str());
  const std::string msg = errorOf([] { defaultConfigDir(); });
  EXPECT_NE(msg.find("VSGRASP_CONFIG_DIR=" + missing + ": not a folder"), std::string::npos) << msg;
}

TEST(Modules, UnloadableFileAndMissingEntryPointAreErrors) {
  // A file by a module's name that is no shared object: dlerror() is in the message.
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe").parent_path();
  const fs::path bogus = exe_dir / ("vsgrasp_test_bogus_" + std::to_string(getpid()) + ".so");
  std::ofstream(bogus) << std::string(4096, 'x');  // long enough for the loader to read an ELF header
  const std::string bad = errorOf([&] { loadModule(bogus.filename().string(), "entry"); });
  fs::remove(bogus);
  EXPECT_NE(bad.find(bogus.string() + ": cannot load module: "), std::string::npos) << bad;
  EXPECT_NE(bad.find("ELF"), std::string::npos) << bad;  // dlerror(): "invalid ELF header"

  const std::string no_entry = errorOf([] { loadModule("vsgrasp_image_codecs.so", "vsgrasp_no_such_entry"); });
  EXPECT_NE(no_entry.find("vsgrasp_image_codecs.so: module has no entry point vsgrasp_no_such_entry"),
            std::string::npos)
      << no_entry;
}

TEST(Modules, ImageCodecsModuleReadsWhatOpenCvWrote) {
  const fs::path dir = fs::temp_directory_path() / ("vsgrasp_test_modules_" + std::to_string(getpid()));
  fs::create_directories(dir);
  cv::Mat img(7, 5, CV_16UC1);
  for (int i = 0; i < int(img.total()); ++i) img.at<std::uint16_t>(i) = std::uint16_t(1000 + 97 * i);
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), img));       // OpenCV linked directly here
  const cv::Mat back = readImageFile((dir / "a.png").string());  // through the module
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
  writeImage((dir / "b.png").string(), img);  // and back through the module
  EXPECT_EQ(cv::norm(cv::imread((dir / "b.png").string(), cv::IMREAD_UNCHANGED), img, cv::NORM_INF), 0.0);
  EXPECT_NE(errorOf([&] { readImageFile((dir / "none.png").string()); }).find("none.png: no such image file"),
            std::string::npos);
  fs::remove_all(dir);
}

// The mapping of /proc/self/smaps holding `addr`: its name ("[heap]", ...) and VmFlags.
struct Mapping {
  std::string name, flags;
};
Mapping mappingOf(std::uintptr_t addr) {
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  Mapping m;
  bool inside = false;
  while (std::getline(smaps, line)) {
    unsigned long lo = 0, hi = 0;
    char perms[8] = {};
    if (std::sscanf(line.c_str(), "%lx-%lx %7s", &lo, &hi, perms) == 3) {  // a mapping's header line
      inside = lo <= addr && addr < hi;
      if (inside) m.name = line.substr(line.find_last_of(' ') + 1);
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      m.flags = line + " ";
    }
  }
  return m;
}

TEST(HeapTuning, VgaBuffersComeFromAHugePageHeap) {
  if (VSGRASP_MALLOC_IS_ASAN)
    GTEST_SKIP() << "AddressSanitizer replaces malloc: glibc's mallopt() tuning does not apply";
  tuneHeapForLargeBuffers();
  // A 640x480 float image (1.2 MB) is no separate mmap any more: it lies in the brk heap.
  void* p = std::malloc(640 * 480 * sizeof(float));
  ASSERT_NE(p, nullptr);
  const Mapping block = mappingOf(reinterpret_cast<std::uintptr_t>(p));
  std::free(p);
  EXPECT_EQ(block.name, "[heap]");

  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  std::getline(thp, mode);
  if (mode.empty() || mode.find("[never]") != std::string::npos)
    GTEST_SKIP() << "/sys/kernel/mm/transparent_hugepage/enabled: THP unavailable, only mallopt() is checked";
  // The reserve at the top of the heap carries the huge-page advice ("hg" in VmFlags).
  const Mapping top = mappingOf(reinterpret_cast<std::uintptr_t>(sbrk(0)) - 1);
  EXPECT_EQ(top.name, "[heap]");
  EXPECT_NE(top.flags.find(" hg "), std::string::npos) << top.flags;
}
