#include "vsgrasp/clouds/crash_handler.h"

#include <cxxabi.h>
#include <execinfo.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>

namespace vsgrasp {

namespace {

constexpr std::array<int, 5> kFatalSignals = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
constexpr int kMaxFrames = 64;

// Everything the handler needs, set up before any signal: fixed buffers, no allocation.
char g_program[64] = "vsgrasp";
char g_report_path[4096] = "";
char g_report_dir[4096] = "";
std::atomic<bool> g_handling{false};
alignas(16) char g_alt_stack[64 * 1024];

// --- async-signal-safe output -----------------------------------------------------------
void put(int fd, const char* s) {
  if (fd < 0) return;
  std::size_t n = std::strlen(s);
  while (n > 0) {
    const ssize_t w = ::write(fd, s, n);
    if (w <= 0) return;
    s += w, n -= std::size_t(w);
  }
}
void putNumber(int fd, unsigned long long v, int base = 10) {
  char buf[32];
  int i = sizeof buf - 1;
  buf[i] = '\0';
  do buf[--i] = "0123456789abcdef"[v % unsigned(base)], v /= unsigned(base);
  while (v > 0 && i > 0);
  if (base == 16) put(fd, "0x");
  put(fd, buf + i);
}

const char* signalName(int sig) {
  switch (sig) {
    case SIGSEGV:
      return "SIGSEGV (segmentation fault)";
    case SIGBUS:
      return "SIGBUS (bus error)";
    case SIGFPE:
      return "SIGFPE (arithmetic exception)";
    case SIGILL:
      return "SIGILL (illegal instruction)";
    case SIGABRT:
      return "SIGABRT (abort)";
    default:
      return "a fatal signal";
  }
}

// What the report says of the signal, to one descriptor.
void writeHeader(int fd, int sig, const siginfo_t* info) {
  const long tid = syscall(SYS_gettid);
  char thread[32] = "?";
  prctl(PR_GET_NAME, thread, 0, 0, 0);
  thread[sizeof thread - 1] = '\0';
  put(fd, "\n");
  put(fd, g_program);
  put(fd, ": fatal signal ");
  putNumber(fd, unsigned(sig));
  put(fd, " ");
  put(fd, signalName(sig));
  if (info && (info->si_code == SI_USER || info->si_code == SI_TKILL || info->si_code == SI_QUEUE)) {
    put(fd, ", sent by process ");
    putNumber(fd, unsigned(info->si_pid));
  } else if (info && sig != SIGABRT) {
    put(fd, " at address ");
    putNumber(fd, reinterpret_cast<unsigned long long>(info->si_addr), 16);
  }
  put(fd, "\nthread ");
  putNumber(fd, unsigned(tid));
  put(fd, " '");
  put(fd, thread);
  put(fd, tid == long(getpid()) ? "' (the main thread)" : "' (not the main thread)");
  put(fd, " of process ");
  putNumber(fd, unsigned(getpid()));
  put(fd, "\nbacktrace, innermost frame first:\n");
}

void handleFatalSignal(int sig, siginfo_t* info, void*) {
  // One report: a second thread that faults meanwhile waits for the first to end the process.
  if (g_handling.exchange(true)) {
    for (;;) pause();
  }
  void* frames[kMaxFrames];
  const int n = backtrace(frames, kMaxFrames);
  int file = -1;
  if (g_report_path[0] != '\0') {
    if (g_report_dir[0] != '\0') mkdir(g_report_dir, 0755);  // EEXIST is fine
    file = open(g_report_path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  }
  for (int fd : {STDERR_FILENO, file}) {
    if (fd < 0) continue;
    writeHeader(fd, sig, info);
    backtrace_symbols_fd(frames, n, fd);
  }
  if (file >= 0) {
    // Where each module was loaded: what symbolizeCrashReport() needs for frames without a name.
    put(file, "memory map:\n");
    const int maps = open("/proc/self/maps", O_RDONLY | O_CLOEXEC);
    char buf[4096];
    ssize_t r;
    while (maps >= 0 && (r = read(maps, buf, sizeof buf)) > 0) {
      if (::write(file, buf, std::size_t(r)) != r) break;
    }
    if (maps >= 0) close(maps);
    close(file);
    put(STDERR_FILENO, "crash report: ");
    put(STDERR_FILENO, g_report_path);
    put(STDERR_FILENO, "\n");
  }
  // Die of the same signal: the default action, delivered when this handler returns.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(sig, &dfl, nullptr);
  raise(sig);
}

void copyTo(char* dst, std::size_t size, const std::string& s) {
  const std::size_t n = std::min(size - 1, s.size());
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
}

// --- symbolisation, after the fact ---------------------------------------------------------
std::string demangle(const std::string& name) {
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> d(abi::__cxa_demangle(name.c_str(), nullptr, nullptr, &status), std::free);
  return status == 0 && d ? std::string(d.get()) : name;
}

// addr2line's function and line for OFFSET in MODULE ("" when it cannot tell).
std::string addr2line(const std::string& module, const std::string& offset) {
  if (module.empty() || module.find('\'') != std::string::npos || access(module.c_str(), R_OK) != 0) return "";
  const std::string cmd = "addr2line -f -C -e '" + module + "' " + offset + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "";
  char fn[4096] = "", line[4096] = "";
  const bool ok = std::fgets(fn, sizeof fn, p) && std::fgets(line, sizeof line, p);
  pclose(p);
  if (!ok) return "";
  std::string f(fn), l(line);
  while (!f.empty() && f.back() == '\n') f.pop_back();
  while (!l.empty() && l.back() == '\n') l.pop_back();
  if (f.empty() || f == "??") return "";
  return l.rfind("??", 0) == 0 ? f : f + " at " + l;
}

}  // namespace

void installCrashHandler(const char* program) {
  copyTo(g_program, sizeof g_program, program ? program : "vsgrasp");
  void* warm[2];
  backtrace(warm, 2);  // loads libgcc_s now, not inside the handler
  stack_t ss{};
  ss.ss_sp = g_alt_stack;
  ss.ss_size = sizeof g_alt_stack;
  sigaltstack(&ss, nullptr);
  struct sigaction sa {};
  sa.sa_sigaction = handleFatalSignal;
  sa.sa_flags = SA_SIGINFO | SA_ONSTACK;
  sigemptyset(&sa.sa_mask);
  for (int sig : kFatalSignals) sigaction(sig, &sa, nullptr);
}

void setCrashReportFile(const std::string& path) {
  copyTo(g_report_path, sizeof g_report_path, path);
  const auto slash = path.rfind('/');
  copyTo(g_report_dir, sizeof g_report_dir, slash == std::string::npos ? std::string() : path.substr(0, slash));
}

std::string symbolizeCrashReport(const std::string& report) {
  // A frame line of backtrace_symbols_fd: MODULE(SYMBOL+0xOFF)[0xADDR] or MODULE(+0xOFF)[0xADDR].
  std::istringstream in(report);
  std::ostringstream out;
  std::string line;
  int frame = 0;
  bool in_frames = false;
  while (std::getline(in, line)) {
    if (line.rfind("backtrace, innermost frame first:", 0) == 0) {
      in_frames = true;
      out << "symbolised backtrace, innermost frame first:\n";
      continue;
    }
    if (line.rfind("memory map:", 0) == 0) break;
    if (!in_frames) continue;
    const auto open = line.find('('), plus = line.find('+', open == std::string::npos ? 0 : open),
               close = line.find(')', open == std::string::npos ? 0 : open);
    if (open == std::string::npos || plus == std::string::npos || close == std::string::npos || plus > close) {
      out << "  #" << frame++ << " " << line << "\n";
      continue;
    }
    const std::string module = line.substr(0, open), symbol = line.substr(open + 1, plus - open - 1),
                      offset = line.substr(plus + 1, close - plus - 1);
    std::string what;
    if (symbol.empty()) {
      // A return address: the call is the byte before it (a noreturn call ends its function).
      char before[32];
      std::snprintf(before, sizeof before, "0x%llx", std::strtoull(offset.c_str(), nullptr, 16) - 1);
      what = addr2line(module, before);
    } else {
      what = demangle(symbol) + " + " + offset;
    }
    out << "  #" << frame++ << " " << (what.empty() ? line : what) << "  (" << module << ")\n";
  }
  if (!in_frames) return report;
  // The symbolised frames go before the memory map, which is long and only for tools.
  const auto map = report.find("memory map:\n");
  if (map == std::string::npos) return report + "\n" + out.str();
  return report.substr(0, map) + out.str() + report.substr(map);
}

}  // namespace vsgrasp
