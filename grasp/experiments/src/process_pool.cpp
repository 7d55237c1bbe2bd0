#include "vsgrasp/experiments/process_pool.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <thread>

#include "vsgrasp/clouds/error.h"

extern char** environ;

namespace vsgrasp {

namespace {

std::atomic<bool> g_pool_interrupted{false};
void onPoolSignal(int) { g_pool_interrupted = true; }

using PoolClock = std::chrono::steady_clock;

struct RunningChild {
  std::size_t index = 0;
  PoolClock::time_point start;
  bool killed = false;
};

pid_t spawnChild(const ChildProcess& c) {
  if (c.argv.empty()) throw Error("process pool: a child without a program");
  if (c.prepare) c.prepare();
  std::vector<std::string> args = c.argv;
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, c.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addclose(&fa, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw Error("cannot start " + c.argv[0] + ": " + std::strerror(rc));
  return pid;
}

void killAll(std::map<pid_t, RunningChild>& running) {
  for (auto& [pid, r] : running) kill(pid, SIGKILL);
  for (auto& [pid, r] : running)
    while (waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
    }
  running.clear();
}

ChildExit exitOf(int status, const RunningChild& r) {
  ChildExit e;
  e.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  e.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  e.timed_out = r.killed;
  e.wall_s = std::chrono::duration<double>(PoolClock::now() - r.start).count();
  return e;
}

}  // namespace

bool runChildProcesses(const std::vector<ChildProcess>& children, int jobs,
                       const std::function<void(std::size_t, const ChildExit&)>& on_exit) {
  struct sigaction sa {};
  sa.sa_handler = onPoolSignal;
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  const auto restore = [&] {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  };
  std::map<pid_t, RunningChild> running;
  std::size_t next = 0;
  try {
    while (next < children.size() || !running.empty()) {
      if (g_pool_interrupted) {
        killAll(running);
        restore();
        return false;
      }
      while (next < children.size() && int(running.size()) < std::max(1, jobs)) {
        const pid_t pid = spawnChild(children[next]);
        running[pid] = {next++, PoolClock::now(), false};
      }
      int status = 0;
      const pid_t pid = waitpid(-1, &status, WNOHANG);
      if (pid > 0 && running.count(pid)) {
        const RunningChild r = running[pid];
        running.erase(pid);
        if (on_exit) on_exit(r.index, exitOf(status, r));
        continue;
      }
      for (auto& [p, r] : running) {
        const double timeout = children[r.index].timeout_s;
        const double wall = std::chrono::duration<double>(PoolClock::now() - r.start).count();
        if (!r.killed && timeout > 0 && wall > timeout) kill(p, SIGKILL), r.killed = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  } catch (...) {
    killAll(running);
    restore();
    throw;
  }
  restore();
  return true;
}

}  // namespace vsgrasp
