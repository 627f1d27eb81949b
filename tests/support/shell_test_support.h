// For tests that drive a program as a user would: run one shell command
// line and collect what it writes to stdout.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace pf {

struct ShellRun {
  int status = -1;  // the exit status; -1 if the shell could not be started or a signal ended it
  std::string out;  // stdout (append 2>&1 to the command line for stderr too)
};

inline ShellRun RunShell(const std::string& command_line) {
  ShellRun r;
  FILE* pipe = popen(command_line.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) r.out.append(buf, n);
  const int st = pclose(pipe);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// The exit status of a shell command line whose output is not needed
// (std::system: stdout and stderr go where the test's go); -1 if a signal
// ended it.
inline int ShellStatus(const std::string& command_line) {
  const int st = std::system(command_line.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace pf
