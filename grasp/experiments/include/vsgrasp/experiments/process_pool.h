#pragma once
// Child processes, at most N at a time: how campaigns run their trials
// (`vsgrasp trials`, and `bench faults` through it). Each child writes stdout
// and stderr into its own log, with stdin closed; a wall-time limit kills it.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace vsgrasp {

struct ChildProcess {
  std::vector<std::string> argv;  // argv[0]: the program's path
  std::string log;                // stdout and stderr go here (created or truncated)
  double timeout_s = 0;           // wall time before SIGKILL; 0: none
  std::function<void()> prepare;  // run just before it starts (e.g. its output folder); may throw
};

struct ChildExit {
  int exit_code = -1;      // -1: it died of a signal
  int signal = 0;          // the signal that ended it, 0 when it exited
  bool timed_out = false;  // killed for going over timeout_s
  double wall_s = 0;
};

// Runs `children` in order, at most `jobs` at once; `on_exit(i, e)` as child i
// ends, in this thread. SIGINT or SIGTERM while it runs kills the running ones
// and starts no more: returns false. Throws vsgrasp::Error naming the program
// when one cannot be started (the running ones are killed first).
bool runChildProcesses(const std::vector<ChildProcess>& children, int jobs,
                       const std::function<void(std::size_t, const ChildExit&)>& on_exit);

}  // namespace vsgrasp
