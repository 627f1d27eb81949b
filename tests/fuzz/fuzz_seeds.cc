// Writes the seed corpus of every fuzz harness into OUT/<harness>/: the
// repository's own files of each kind (configs, shipped models' configs,
// policies, progress and validation files), and files made with the
// project's API where the repository holds none (path CSVs, checkpoints of a
// small training run, track logs, --set lists). ctest runs it before the
// replays; scripts/fuzz.sh before fuzzing.
//
//   fuzz_seeds OUT
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "train/trainer.h"
#include "checkpoint_config.h"
#include "common/error.h"
#include "common/io.h"
#include "config/config.h"
#include "control/pure_pursuit.h"
#include "eval/evaluate.h"
#include "eval/results_io.h"
#include "track/path.h"

namespace {

namespace fs = std::filesystem;
using namespace pf;

int g_written = 0;

void Put(const std::string& out, const std::string& harness, const std::string& name, const std::string& bytes) {
  MakeDirs(out + "/" + harness);
  WriteFileAtomic(out + "/" + harness + "/" + name, bytes);
  ++g_written;
}

// Repository files matching "DIR/*/NAME" and "DIR/*/*/NAME" (models), or
// every file of DIR ending in `suffix` (configs).
std::vector<fs::path> RepoFiles(const std::string& dir, const std::string& name_or_suffix, bool nested) {
  std::vector<fs::path> out;
  const fs::path root = fs::path(PATHFOLLOW_SOURCE_DIR) / dir;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const std::string f = it->path().filename().string();
    const bool match = nested ? f == name_or_suffix
                              : f.size() >= name_or_suffix.size() &&
                                    f.compare(f.size() - name_or_suffix.size(), std::string::npos, name_or_suffix) == 0;
    if (it->is_regular_file() && match) out.push_back(it->path());
  }
  return out;
}

void CopyRepoFiles(const std::string& out, const std::string& harness, const std::vector<fs::path>& files) {
  for (const fs::path& f : files) {
    std::string name = fs::relative(f, PATHFOLLOW_SOURCE_DIR).string();
    for (char& c : name)
      if (c == '/') c = '_';
    Put(out, harness, name, ReadFile(f.string()));
  }
}

void PathSeeds(const std::string& out) {
  Config cfg;
  cfg.path.length = 60.0;
  for (std::uint64_t seed : {1ULL, 2ULL, 1'000'000'000'000ULL})
    Put(out, "path_csv", "generated_" + std::to_string(seed) + ".csv",
        PathToCsv(GeneratePath(seed, cfg.path, cfg.vehicle)));
}

void ConfigSeeds(const std::string& out) {
  CopyRepoFiles(out, "config_toml", RepoFiles("configs", ".toml", false));
  CopyRepoFiles(out, "config_toml", RepoFiles("models", "config.toml", true));
  const Config defaults;
  Put(out, "config_toml", "resolved_defaults.toml", ConfigToToml(defaults));
  // --set: every setting at its default, all at once and one section per file.
  Config cfg;
  std::string all, section_lines, section;
  auto flush = [&] {
    if (!section_lines.empty()) Put(out, "config_set", "section_" + section + ".txt", section_lines);
    section_lines.clear();
  };
  for (const ConfigField& f : ConfigFields()) {
    if (f.section != section) {
      flush();
      section = f.section;
    }
    // The resolved TOML's value text is what --set takes too.
    const std::string toml = ConfigToToml(cfg);
    const std::string key_line = "\n" + f.key + " = ";
    const auto at = toml.find(key_line, toml.find("[" + f.section + "]\n"));
    const std::string value = toml.substr(at + key_line.size(), toml.find('\n', at + 1) - at - key_line.size());
    const std::string line = f.name() + "=" + value + "\n";
    all += line;
    section_lines += line;
  }
  flush();
  Put(out, "config_set", "all_defaults.txt", all);
}

// A small training run (checkpoint_config.h): its checkpoint after two
// episodes and when finished, and its policy files.
void TrainingSeeds(const std::string& out) {
  const std::string run = out + "/.training_run";
  fs::remove_all(run);
  const Config cfg = fuzz::CheckpointRunConfig();
  TrainOptions o;
  o.run_dir = run;
  o.progress_line = false;
  o.stop_after_episodes = 2;
  Train(cfg, o);
  Put(out, "checkpoint", "after_2_episodes.safetensors", ReadFile(run + "/" + kCheckpointFileName));
  o.resume = true;
  o.stop_after_episodes = -1;
  Train(cfg, o);
  Put(out, "checkpoint", "finished.safetensors", ReadFile(run + "/" + kCheckpointFileName));
  Put(out, "policy_file", "small_best.safetensors", ReadFile(run + "/policy_best.safetensors"));
  Put(out, "policy_file", "small_last.safetensors", ReadFile(run + "/policy_last.safetensors"));
  Put(out, "result_csv", "small_progress.csv", ReadFile(run + "/progress.csv"));
  Put(out, "result_csv", "small_validation.csv", ReadFile(run + "/validation.csv"));
  fs::remove_all(run);
  CopyRepoFiles(out, "policy_file", RepoFiles("models", "policy.safetensors", true));
}

void ResultCsvSeeds(const std::string& out) {
  CopyRepoFiles(out, "result_csv", RepoFiles("models", "progress.csv", true));
  CopyRepoFiles(out, "result_csv", RepoFiles("models", "validation.csv", true));
  CopyRepoFiles(out, "result_csv", RepoFiles("models", "results.csv", true));
  Config cfg;
  cfg.path.length = 40.0;
  cfg.eval.tracks = 2;
  PathFollowEnv env = MakeEnv(cfg);
  PurePursuitController controller(cfg.pure_pursuit);
  const EvalResult r = EvaluateOnSeeds(controller, env, cfg.eval, /*keep_log=*/true);
  Put(out, "result_csv", "track_log.csv", TrackLogCsv(r.tracks[0]));
  Put(out, "result_csv", "track_path.csv", PathToCsv(r.tracks[1].path));
  Put(out, "result_csv", "results.csv", ResultsCsv(r));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  try {
    for (const char* h : {"path_csv", "opendrive", "config_toml", "config_set", "policy_file", "checkpoint", "result_csv"})
      fs::remove_all(out + "/" + h);  // regenerate: no stale seeds of an older build
    PathSeeds(out);
    CopyRepoFiles(out, "opendrive", RepoFiles("tracks", ".xodr", false));
    ConfigSeeds(out);
    TrainingSeeds(out);
    ResultCsvSeeds(out);
  } catch (const Error& e) {
    std::fprintf(stderr, "fuzz_seeds: %s\n", e.what());
    return 1;
  }
  std::printf("fuzz_seeds: wrote %d seed files into %s\n", g_written, out.c_str());
  return 0;
}
