#pragma once
// Runs one benchmark case in a child process (a fresh BDD package, its own
// peak RSS, and a time limit that kills it): `work` writes CSV lines to the
// file descriptor it is given. The first line must come within `first_limit`
// seconds, each further line within `line_limit` seconds of the previous one.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <exception>
#include <functional>
#include <string>

namespace sense::bench {

struct ChildOutput {
  std::string lines;
  bool timed_out = false;
};

inline ChildOutput run_in_child(const std::function<void(int)>& work, double first_limit, double line_limit) {
  using Clock = std::chrono::steady_clock;
  ChildOutput result;
  int fds[2];
  if (pipe(fds) != 0) {
    result.lines = "error: pipe failed\n";
    return result;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    int code = 0;
    try {
      work(fds[1]);
    } catch (const std::exception& e) {
      const std::string out = std::string("error: ") + e.what() + "\n";
      (void)!write(fds[1], out.data(), out.size());
      code = 1;
    }
    close(fds[1]);
    _exit(code);
  }
  close(fds[1]);
  char buffer[4096];
  auto deadline = Clock::now() + std::chrono::duration<double>(first_limit);
  while (true) {
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (left <= 0) {
      result.timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) continue;
    const ssize_t got = read(fds[0], buffer, sizeof buffer);
    if (got <= 0) break;
    result.lines.append(buffer, static_cast<std::size_t>(got));
    deadline = Clock::now() + std::chrono::duration<double>(line_limit);
  }
  close(fds[0]);
  if (result.timed_out) kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  return result;
}

}  // namespace sense::bench
