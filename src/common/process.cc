#include "common/process.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

extern char** environ;

namespace pf {

namespace {

constexpr std::size_t kMaxErrorBytes = 4096;

// Reads both pipes until they close; stderr keeps only its last kMaxErrorBytes.
void Drain(int out_fd, int err_fd, bool keep_output, ToolRun* run) {
  pollfd fds[2] = {{out_fd, POLLIN, 0}, {err_fd, POLLIN, 0}};
  int open = 2;
  char buf[4096];
  while (open > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (pollfd& p : fds) {
      if (p.fd < 0 || !(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(p.fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ::close(p.fd);
        p.fd = -1;
        --open;
        continue;
      }
      if (p.fd == err_fd) {
        run->errors.append(buf, static_cast<std::size_t>(n));
        if (run->errors.size() > kMaxErrorBytes) run->errors.erase(0, run->errors.size() - kMaxErrorBytes);
      } else if (keep_output) {
        run->output.append(buf, static_cast<std::size_t>(n));
      }
    }
  }
}

}  // namespace

std::string ToolRun::LastError() const {
  std::size_t end = errors.size();
  while (end > 0) {
    while (end > 0 && (errors[end - 1] == '\n' || errors[end - 1] == '\r' || errors[end - 1] == ' ')) --end;
    const std::size_t begin = errors.rfind('\n', end == 0 ? 0 : end - 1);
    const std::size_t from = begin == std::string::npos ? 0 : begin + 1;
    if (end > from) return errors.substr(from, end - from);
    if (begin == std::string::npos) break;
    end = begin;
  }
  return "(no message)";
}

ToolRun RunTool(const std::vector<std::string>& argv, bool keep_output) {
  ToolRun run;
  if (argv.empty()) return run;
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) return run;
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    return run;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (err != 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    run.errors = argv[0] + ": cannot start: " + std::string(std::strerror(err)) + "\n";
    return run;
  }
  Drain(out_pipe[0], err_pipe[0], keep_output, &run);
  int st = 0;
  pid_t r;
  do r = ::waitpid(pid, &st, 0);
  while (r < 0 && errno == EINTR);
  if (r == pid) run.status = WIFEXITED(st) ? WEXITSTATUS(st) : WIFSIGNALED(st) ? 128 + WTERMSIG(st) : 255;
  return run;
}

bool ToolOnPath(const std::string& name) {
  if (name.empty()) return false;
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    std::size_t end = dirs.find(':', begin);
    if (end == std::string::npos) end = dirs.size();
    const std::string dir = end > begin ? dirs.substr(begin, end - begin) : ".";
    const std::string file = dir + "/" + name;
    struct stat st {};
    if (::stat(file.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(file.c_str(), X_OK) == 0) return true;
    begin = end + 1;
  }
  return false;
}

std::string AsOperand(const std::string& path) { return !path.empty() && path[0] == '-' ? "./" + path : path; }

}  // namespace pf
