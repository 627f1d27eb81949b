// Fuzz harness: the result CSVs that `pathfollow report` and `summarize`
// read back (report/csv.h): the input goes through ReadCsv and every
// column's Csv::Column, and then, in a run folder that is otherwise
// complete, in turn as the run's progress.csv (WriteReport, SummarizeRun),
// validation.csv, and the shown test track's log and waypoints
// (WriteReport). A file written by hand or damaged must give a report, a
// summary or a one-line error.
#include <cstdint>
#include <sstream>
#include <string>

#include "common/io.h"
#include "config/config.h"
#include "control/pure_pursuit.h"
#include "eval/evaluate.h"
#include "eval/results_io.h"
#include "fuzz_support.h"
#include "report/csv.h"
#include "report/report.h"
#include "report/summary.h"

namespace {

// The first `n` lines of a file of the repository.
std::string Head(const std::string& repo_file, int n) {
  std::istringstream in(pf::ReadFile(std::string(PATHFOLLOW_SOURCE_DIR) + "/" + repo_file));
  std::string out, line;
  for (int i = 0; i < n && std::getline(in, line); ++i) out += line + "\n";
  return out;
}

// A run folder with everything the report and the summary read: the head of
// the shipped model's progress and validation files and an evaluation of
// pure pursuit on 6 short test tracks (the report shows track 6).
const std::string& TemplateRun() {
  static const std::string run = [] {
    using namespace pf;
    const std::string dir = fuzz::ScratchDir() + "/run";
    MakeDirs(dir);
    fuzz::WriteScratchFile("run/progress.csv", Head("models/default/progress.csv", 31));
    fuzz::WriteScratchFile("run/validation.csv", Head("models/default/validation.csv", 11));
    fuzz::WriteScratchFile("run/config.toml", ReadFile(std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/config.toml"));
    Config cfg;
    cfg.path.length = 40.0;
    cfg.eval.tracks = 6;
    PathFollowEnv env = MakeEnv(cfg);
    PurePursuitController controller(cfg.pure_pursuit);
    WriteEvalResults(EvaluateOnSeeds(controller, env, cfg.eval, /*keep_log=*/true), dir + "/eval");
    return dir;
  }();
  return run;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pf;
  const std::string& run = TemplateRun();
  const std::string input(reinterpret_cast<const char*>(data), size);

  const std::string file = fuzz::WriteScratchFile("input.csv", input);
  Csv csv;
  if (fuzz::Accepts([&] { csv = ReadCsv(file); }))
    for (const std::string& name : csv.header) fuzz::Accepts([&] { csv.Column(name, file); });

  for (const char* role : {"progress.csv", "validation.csv", "eval/track_06.csv", "eval/track_06_path.csv"}) {
    const std::string target = std::string("run/") + role;
    const std::string kept = ReadFile(run + "/" + role);
    fuzz::WriteScratchFile(target, input);
    fuzz::Accepts([&] { WriteReport(ReportOptions{run}); });
    if (std::string(role) == "progress.csv") fuzz::Accepts([&] { SummarizeRun(run); });
    fuzz::WriteScratchFile(target, kept);
  }
  return 0;
}
