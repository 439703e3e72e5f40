#pragma once
// Test support: run a program without a shell (an argument may hold any byte but NUL) and collect
// its exit status and its stdout and stderr together.
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

namespace proprio::test {

struct Result {
  int exit_code = -1;  ///< 128 + the signal when a signal ended it
  std::string out;     ///< stdout and stderr together
};

inline Result run_argv(const std::vector<std::string>& argv) {
  int fds[2];
  Result r;
  if (pipe(fds) != 0) return r;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], 1);
    dup2(fds[1], 2);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  close(fds[1]);
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) r.out.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

}  // namespace proprio::test
