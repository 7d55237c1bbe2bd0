#pragma once
// A report of every fatal signal: a process that dies of SIGSEGV, SIGBUS,
// SIGFPE, SIGILL or SIGABRT writes what killed it (signal, address or
// sender, thread) and a backtrace to standard error and, when a report file
// is set, to that file, then dies of the same signal (its exit status says
// so, and a core dump is written where the system is set up for one).
//
// The handler only makes async-signal-safe calls: glibc's backtrace() (its
// first call loads libgcc_s, so installCrashHandler() makes it once) and
// backtrace_symbols_fd(), open/write/close. Frames are named when the symbol
// is exported (the executables link with -rdynamic); the rest are printed as
// module+offset, which symbolizeCrashReport() turns into function names later,
// outside the dying process (addr2line and the C++ demangler).
#include <string>

namespace vsgrasp {

// Installs the handlers (on an alternate stack, so a stack overflow is
// reported too). `program` heads the report. Call once, early in main().
void installCrashHandler(const char* program);

// Also write the report to `path` (its folder is created at the crash if
// needed); "" = standard error only. The path is copied now: nothing is
// allocated when the signal arrives.
void setCrashReportFile(const std::string& path);

// The report text with a "symbolised" section appended: each frame's function
// (demangled) and, when the binary has line tables, its source line. Frames
// that cannot be resolved keep their raw line. Not for a signal handler.
std::string symbolizeCrashReport(const std::string& report);

}  // namespace vsgrasp
