// Fuzz harness: the result CSVs that `pathfollow report` and `summarize`
// read back (common/csv.h): the input goes through ReadCsv and every
// column's Csv::Column, and then, in a run folder that is otherwise
// complete, as the file its header makes it: the run's progress.csv
// (WriteReport, SummarizeRun), validation.csv, or the shown test track's log
// or waypoints (WriteReport). A file written by hand or damaged must give a report, a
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
#include "common/csv.h"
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

  // The input takes the place in the run its header names (a track log has
  // t and cte, a path file x, y and v_ref, a validation file
  // tracks_completed); anything else is the progress file.
  const std::string header = input.substr(0, input.find('\n'));
  const auto has = [&](const char* column) { return header.find(column) != std::string::npos; };
  const bool track_log = has("cte") && (header.rfind("t,", 0) == 0 || has(",t,"));
  const std::string role = has("tracks_completed")     ? "validation.csv"
                           : track_log                  ? "eval/track_06.csv"
                           : has("v_ref") && !has("cte") ? "eval/track_06_path.csv"
                                                         : "progress.csv";
  const std::string kept = ReadFile(run + "/" + role);
  fuzz::WriteScratchFile("run/" + role, input);
  ReportOptions report;
  report.run_dir = run;
  fuzz::Accepts([&] { WriteReport(report); });
  if (role == "progress.csv") fuzz::Accepts([&] { SummarizeRun(run); });
  fuzz::WriteScratchFile("run/" + role, kept);
  return 0;
}
