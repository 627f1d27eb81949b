#include "sweep/launch.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <thread>

#include "train/trainer.h"
#include "common/error.h"
#include "common/io.h"
#include "common/process.h"
#include "sweep/run_state.h"

extern char** environ;

namespace pf {

namespace {

namespace fs = std::filesystem;

constexpr auto kPollInterval = std::chrono::milliseconds(100);

std::string Absolute(const std::string& path) { return fs::absolute(path).lexically_normal().string(); }

void AppendToLog(const std::string& log_file, const std::string& line) {
  if (FILE* f = std::fopen(log_file.c_str(), "a")) {
    std::fputs(line.c_str(), f);
    std::fclose(f);
  }
}

std::string CommandText(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

pid_t SpawnChild(const std::vector<std::string>& argv, const std::string& log_file) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) throw Error("cannot start " + argv[0] + ": " + std::strerror(err));
  return pid;
}

// The exit status of a finished child, 128 + signal if a signal ended it.
int ExitStatus(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return 255;
}

// waitpid without blocking; true (and *status) once the child has ended.
bool Reaped(pid_t pid, int* status) {
  int st = 0;
  pid_t r;
  do r = ::waitpid(pid, &st, WNOHANG);
  while (r < 0 && errno == EINTR);
  if (r == 0) return false;
  *status = r == pid ? ExitStatus(st) : 255;
  return true;
}

bool Interrupted(const std::atomic<bool>* interrupt) { return interrupt && interrupt->load(); }

// A file name as a single-quoted shell word.
std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Runs a Slurm command (no shell); its stdout in *out, or its last line of
// stderr if it failed. Returns the exit status, or -1 if it could not run.
int Capture(const std::vector<std::string>& argv, std::string* out) {
  const ToolRun run = RunTool(argv, /*keep_output=*/true);
  *out = run.status == 0 ? run.output : run.LastError();
  return run.status;
}

std::string FirstLine(const std::string& text) {
  const std::string line = text.substr(0, text.find('\n'));
  return line.empty() ? "(no output)" : line;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) out.push_back(cur), cur.clear();
    else cur += c;
  }
  out.push_back(cur);
  return out;
}

// A short decimal number (a job or array task id; short enough for std::stoi).
bool IsNumber(const std::string& s) {
  return !s.empty() && s.size() <= 9 && s.find_first_not_of("0123456789") == std::string::npos;
}

// The ids of the jobs submitted for this sweep, comma-separated ("" if none).
std::string SubmittedJobs(const std::string& slurm_dir) {
  const std::string jobs_file = slurm_dir + "/jobs";
  std::string list;
  if (FileExists(jobs_file))
    for (const std::string& id : Split(ReadFile(jobs_file), '\n'))
      if (IsNumber(id)) list += (list.empty() ? "" : ",") + id;
  return list;
}

// A second array over the same run folders would start runs twice (the run
// lock would refuse the second, failing its task): submit again only once
// the sweep's earlier jobs have left the queue. If squeue cannot answer,
// sbatch will say what is wrong with the cluster.
void RefuseWhileJobsAreQueued(const std::string& dir) {
  const std::string jobs = SubmittedJobs(SweepMetaDir(dir) + "/slurm");
  if (jobs.empty()) return;
  std::string out;
  if (Capture({"squeue", "-h", "-j", jobs, "-o", "%i"}, &out) != 0) return;
  std::string active;
  for (const std::string& line : Split(out, '\n'))
    if (!line.empty()) active += (active.empty() ? "" : ", ") + line;
  if (!active.empty())
    throw Error(dir + ": Slurm still has this sweep's job(s) " + active +
                " queued or running (squeue); wait for them (pathfollow sweep status) or scancel them, then submit again");
}

}  // namespace

void CheckSlurmFolder(const std::string& dir_in) {
  const std::string dir = Absolute(dir_in);
  auto printable = [&dir] {  // the folder on one line
    std::string out;
    for (const char ch : dir) {
      const unsigned char u = static_cast<unsigned char>(ch);
      if (u >= 0x20 && u < 0x7f) out += ch;
      else if (ch == '\n') out += "\\n";
      else {
        char hex[8];
        std::snprintf(hex, sizeof hex, "\\x%02x", u);
        out += hex;
      }
    }
    return "'" + out + "'";
  };
  for (std::size_t i = 0; i < dir.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(dir[i]);
    if (std::isalnum(c) || (c != 0 && std::strchr("/._-+,=@~:", c) != nullptr)) continue;
    const std::string what = c == '\n' ? "a newline" : c == ' ' ? "a space" : c == '%' ? "'%' (a Slurm pattern)"
                             : c < 0x20 || c >= 0x7f ? "byte " + std::to_string(c)
                                                     : "'" + std::string(1, static_cast<char>(c)) + "'";
    throw Error("sweep --launcher slurm: the folder " + printable() + " has " + what + " at position " +
                std::to_string(i) + "; Slurm needs a folder of letters, digits and / . _ - + , = @ ~ :");
  }
}

namespace {

bool Selected(const SweepRun& run, const std::vector<std::string>& only) {
  if (only.empty()) return true;
  for (const std::string& name : only)
    if (name == run.name) return true;
  return false;
}

}  // namespace

std::string SelfExecutable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the pathfollow executable (/proc/self/exe): " + ec.message());
  return p.string();
}

int RunChildProcess(const std::vector<std::string>& argv, const std::string& log_file,
                    const std::atomic<bool>* interrupt) {
  const pid_t pid = SpawnChild(argv, log_file);
  bool signalled = false;
  int status = 0;
  while (!Reaped(pid, &status)) {
    if (Interrupted(interrupt) && !signalled) {
      ::kill(pid, SIGTERM);
      signalled = true;
    }
    std::this_thread::sleep_for(kPollInterval);
  }
  return status;
}

int RunSweepTask(const std::string& dir_in, const SweepPlan& plan, const SweepRun& run, const std::string& exe,
                 const std::atomic<bool>* interrupt) {
  const std::string dir = Absolute(dir_in);
  const std::string run_dir = SweepRunDir(dir, run);
  const std::string log = SweepLogFile(dir, run);
  const std::string marks = SweepMetaDir(dir) + "/state/" + run.name;
  const RunTaskLock lock(dir, run);
  if (InspectRun(dir, run).state == RunState::kDone) return kTaskDone;
  ClearRunFailure(dir, run);

  // One step: skipped if its marker exists, else run and marked when it succeeded.
  auto step = [&](const std::string& name, const std::vector<std::string>& argv) -> int {
    const std::string marker = marks + ".step_" + name;
    if (FileExists(marker)) return kTaskDone;
    AppendToLog(log, "sweep: " + run.name + ": " + CommandText(argv) + "\n");
    const int status = RunChildProcess(argv, log, interrupt);
    if (Interrupted(interrupt) || status == kTaskInterrupted) {
      AppendToLog(log, "sweep: " + run.name + ": stopped during " + name + "; run the sweep again to continue\n");
      return kTaskInterrupted;
    }
    if (status != 0) {
      MarkRunFailed(dir, run, name + " exited with status " + std::to_string(status) + " (see " + log + ")");
      return kTaskFailed;
    }
    WriteFileAtomic(marker, "done\n");
    return kTaskDone;
  };

  std::vector<std::string> train = {exe, "train", "--quiet"};
  if (FileExists(run_dir + "/" + kCheckpointFileName)) {
    train.insert(train.end(), {"--resume", run_dir});
  } else {
    train.insert(train.end(), {"--out", run_dir, "--config", SweepMetaDir(dir) + "/configs/" + run.name + ".toml"});
  }
  if (int s = step("train", train); s != kTaskDone) return s;
  const std::string config = run_dir + "/config.toml";
  if (plan.steps.eval_last) {
    if (int s = step("eval_last", {exe, "eval", "--quiet", "--policy", run_dir + "/policy_last.safetensors", "--config",
                                   config, "--out", run_dir + "/eval_last"});
        s != kTaskDone)
      return s;
  }
  if (plan.steps.validation_tracks > 0) {
    if (int s = step("eval_validation",
                     {exe, "eval", "--quiet", "--policy", run_dir + "/policy.safetensors", "--config", config,
                      "--first-seed", std::to_string(kValidationSeedBase), "--tracks",
                      std::to_string(plan.steps.validation_tracks), "--out", run_dir + "/eval_validation"});
        s != kTaskDone)
      return s;
  }
  if (plan.steps.robustness) {
    std::vector<std::string> argv = {exe,      "robustness", "--policy", run_dir + "/policy.safetensors",
                                     "--config", config,     "--threads", "1",
                                     "--out",    run_dir + "/robustness"};
    if (!plan.steps.robustness_conditions.empty())
      argv.insert(argv.end(), {"--conditions", plan.steps.robustness_conditions});
    if (int s = step("robustness", argv); s != kTaskDone) return s;
  }
  MarkRunDone(dir, run);
  AppendToLog(log, "sweep: " + run.name + ": done\n");
  return kTaskDone;
}

int RunSweepLocal(const std::string& dir_in, const SweepPlan& plan, int jobs, const std::string& exe,
                  const std::atomic<bool>* interrupt, const std::function<void(const LocalProgress&)>& on_progress,
                  const std::vector<std::string>& only) {
  if (jobs < 1) throw Error("sweep: --jobs must be at least 1");
  const std::string dir = Absolute(dir_in);
  struct Running {
    pid_t pid;
    const SweepRun* run;
  };
  std::vector<const SweepRun*> waiting;
  std::map<std::string, long long> episodes;  // per run, refreshed while it runs
  LocalProgress p;
  for (const SweepRun& r : plan.runs) {
    if (!Selected(r, only)) continue;
    ++p.total;
    const RunStatus s = InspectRun(dir, r);
    p.episodes_total += r.total_episodes;
    episodes[r.name] = s.state == RunState::kDone ? r.total_episodes : s.episodes_done;
    if (s.state == RunState::kDone) ++p.done;
    else waiting.push_back(&r);
  }
  std::vector<Running> running;
  bool signalled = false;
  auto last_report = std::chrono::steady_clock::now() - std::chrono::hours(1);
  std::size_t next = 0;
  for (;;) {
    while (!Interrupted(interrupt) && running.size() < static_cast<std::size_t>(jobs) && next < waiting.size()) {
      const SweepRun* r = waiting[next++];
      running.push_back({SpawnChild({exe, "sweep", "task", dir, r->name}, SweepLogFile(dir, *r)), r});
    }
    if (Interrupted(interrupt) && !signalled) {
      for (const Running& c : running) ::kill(c.pid, SIGTERM);
      signalled = true;
    }
    for (std::size_t i = 0; i < running.size();) {
      int status = 0;
      if (!Reaped(running[i].pid, &status)) {
        ++i;
        continue;
      }
      const SweepRun& r = *running[i].run;
      if (status == kTaskDone) {
        ++p.done;
        episodes[r.name] = r.total_episodes;
      } else if (status != kTaskInterrupted) {
        ++p.failed;
      }
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
    }
    const bool finished = running.empty() && (next == waiting.size() || Interrupted(interrupt));
    const auto now = std::chrono::steady_clock::now();
    if (finished || now - last_report > std::chrono::seconds(1)) {
      last_report = now;
      for (const Running& c : running) episodes[c.run->name] = InspectRun(dir, *c.run).episodes_done;
      p.running = static_cast<int>(running.size());
      p.waiting = static_cast<int>(waiting.size() - next);
      p.episodes_done = 0;
      for (const auto& [name, n] : episodes) p.episodes_done += n;
      if (on_progress) on_progress(p);
    }
    if (finished) break;
    std::this_thread::sleep_for(kPollInterval);
  }
  if (Interrupted(interrupt)) return kTaskInterrupted;
  return p.failed > 0 ? kTaskFailed : kTaskDone;
}

std::string SlurmArrayScript(const std::string& dir_in, const SweepPlan& plan, const std::vector<int>& indices,
                             const std::string& exe) {
  const std::string dir = Absolute(dir_in);
  CheckSlurmFolder(dir);
  std::string array;
  for (int i : indices) array += (array.empty() ? "" : ",") + std::to_string(i);
  if (plan.slurm.max_parallel > 0) array += "%" + std::to_string(plan.slurm.max_parallel);
  std::ostringstream o;
  o << "#!/bin/bash\n"
    << "# pathfollow sweep '" << plan.name << "': one array task per unfinished run (docs/sweeps.md).\n"
    << "# Task K runs run K of " << dir << "/_sweep/plan.json; finished work is skipped,\n"
    << "# an interrupted training continues from its checkpoint.\n"
    << "#SBATCH --job-name=pf-" << plan.name << "\n"
    << "#SBATCH --array=" << array << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << plan.slurm.cpus_per_task << "\n"
    << "#SBATCH --time=" << plan.slurm.time << "\n";
  if (!plan.slurm.partition.empty()) o << "#SBATCH --partition=" << plan.slurm.partition << "\n";
  if (!plan.slurm.mem.empty()) o << "#SBATCH --mem=" << plan.slurm.mem << "\n";
  o << "#SBATCH --output=" << dir << "/_sweep/logs/slurm-%A_%a.out\n"
    << "#SBATCH --open-mode=append\n"
    << "#SBATCH --requeue\n";
  if (plan.slurm.signal_seconds > 0) o << "#SBATCH --signal=B:USR1@" << plan.slurm.signal_seconds << "\n";
  for (const std::string& e : plan.slurm.extra) o << "#SBATCH " << e << "\n";
  o << "set -u\n"
    << "exe=" << ShellQuote(exe) << "\n"
    << "dir=" << ShellQuote(dir) << "\n"
    << "# SIGUSR1 (the time limit is near): checkpoint, then requeue this task.\n"
    << "# SIGTERM (scancel, preemption): checkpoint and stop.\n"
    << "requeue=0\n"
    << "child=\n"
    << "trap 'requeue=1; [ -n \"$child\" ] && kill -TERM \"$child\" 2>/dev/null' USR1\n"
    << "trap '[ -n \"$child\" ] && kill -TERM \"$child\" 2>/dev/null' TERM\n"
    << "\"$exe\" sweep task \"$dir\" --index \"$SLURM_ARRAY_TASK_ID\" &\n"
    << "child=$!\n"
    << "while kill -0 \"$child\" 2>/dev/null; do wait \"$child\"; done\n"
    << "wait \"$child\"\n"
    << "status=$?\n"
    << "if [ \"$status\" -eq " << kTaskInterrupted << " ] && [ \"$requeue\" -eq 1 ]; then\n"
    << "  echo \"pathfollow sweep: task $SLURM_ARRAY_TASK_ID checkpointed before the time limit; requeued\"\n"
    << "  scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\"\n"
    << "fi\n"
    << "exit \"$status\"\n";
  return o.str();
}

std::string SubmitSlurmSweep(const std::string& dir_in, const SweepPlan& plan, const std::string& exe, bool dry_run,
                             std::string* job_id, const std::vector<std::string>& only) {
  const std::string dir = Absolute(dir_in);
  job_id->clear();
  std::vector<int> indices;
  for (std::size_t i = 0; i < plan.runs.size(); ++i)
    if (Selected(plan.runs[i], only) && InspectRun(dir, plan.runs[i]).state != RunState::kDone)
      indices.push_back(static_cast<int>(i));
  const std::string slurm_dir = SweepMetaDir(dir) + "/slurm";
  const std::string script = slurm_dir + "/array.sh";
  if (indices.empty()) return script;
  if (!dry_run) RefuseWhileJobsAreQueued(dir);
  MakeDirs(slurm_dir);
  WriteFileAtomic(script, SlurmArrayScript(dir, plan, indices, exe));
  if (dry_run) return script;
  std::string out;
  const int status = Capture({"sbatch", "--parsable", script}, &out);
  if (status != 0)
    throw Error("sbatch " + script + " failed (status " + std::to_string(status) + "): " + FirstLine(out));
  const std::string id = FirstLine(out).substr(0, FirstLine(out).find(';'));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw Error("sbatch " + script + ": unexpected reply '" + FirstLine(out) + "'");
  std::string jobs = FileExists(slurm_dir + "/jobs") ? ReadFile(slurm_dir + "/jobs") : "";
  WriteFileAtomic(slurm_dir + "/jobs", jobs + id + "\n");
  *job_id = id;
  return script;
}

std::string SweepStatusTable(const std::string& dir_in, const SweepPlan& plan) {
  const std::string dir = Absolute(dir_in);
  std::map<int, std::string> slurm;  // array task index -> "STATE (job, time, reason)"
  const std::string job_list = SubmittedJobs(SweepMetaDir(dir) + "/slurm");
  const bool have_slurm = !job_list.empty();
  std::string slurm_note;
  if (have_slurm) {
    std::string out;
    // Finished tasks from accounting, where the cluster keeps it; later
    // jobs (resubmissions) overwrite earlier ones.
    if (Capture({"sacct", "-n", "-P", "-X", "-j", job_list, "--format=JobID,State,ExitCode,Elapsed"}, &out) == 0)
      for (const std::string& line : Split(out, '\n')) {
        const std::vector<std::string> f = Split(line, '|');
        if (f.size() < 4 || f[0].find('_') == std::string::npos) continue;
        const std::string task = f[0].substr(f[0].find('_') + 1);
        if (!IsNumber(task)) continue;
        slurm[std::stoi(task)] = f[1] + " (job " + f[0] + ", exit " + f[2] + ", " + f[3] + ")";
      }
    const int squeue = Capture({"squeue", "-h", "-r", "-j", job_list, "-o", "%F|%K|%T|%M|%R"}, &out);
    if (squeue != 0) slurm_note = "squeue failed (status " + std::to_string(squeue) + "): " + FirstLine(out);
    if (squeue == 0)
      for (const std::string& line : Split(out, '\n')) {
        const std::vector<std::string> f = Split(line, '|');
        if (f.size() < 5 || !IsNumber(f[1])) continue;
        slurm[std::stoi(f[1])] = f[2] + " (job " + f[0] + "_" + f[1] + ", " + f[3] + ", " + f[4] + ")";
      }
  }
  std::ostringstream o;
  o << "| # | Run | Setting | Seed | State | Episodes |" << (have_slurm ? " Slurm |" : "") << "\n"
    << "|---:|:---|:---|---:|:---|---:|" << (have_slurm ? ":---|" : "") << "\n";
  int done = 0;
  for (std::size_t i = 0; i < plan.runs.size(); ++i) {
    const SweepRun& r = plan.runs[i];
    const RunStatus s = InspectRun(dir, r);
    done += s.state == RunState::kDone ? 1 : 0;
    o << "| " << i << " | " << r.name << " | " << r.setting << " | " << r.seed << " | " << RunStateName(s.state)
      << (s.failure.empty() ? "" : ": " + s.failure) << " | " << s.episodes_done << "/" << r.total_episodes << " |";
    if (have_slurm) {
      const auto it = slurm.find(static_cast<int>(i));
      o << " " << (it == slurm.end() ? "-" : it->second) << " |";
    }
    o << "\n";
  }
  o << "\n" << done << " of " << plan.runs.size() << " runs done.\n";
  if (!slurm_note.empty()) o << "(" << slurm_note << ")\n";
  return o.str();
}

}  // namespace pf
