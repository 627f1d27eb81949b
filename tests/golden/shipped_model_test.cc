// The shipped learned controllers (models/*/: policies and the adaptive MPC)
// still give the results committed beside
// them: a change to the environment, the perturbations, the projection, the
// networks or the policy file that alters what a published policy does fails
// here. Each case is a model folder and one of its evaluations; the
// evaluation's own config.toml (if it has one) says in which world it drove.
//
// A build with the arithmetic the files were written with (support/golden.h:
// the default build, x86-64-v3, on any CPU that runs it) gives identical
// numbers: every per-track value is checked, the tolerance only allows for
// the file's 6 decimals. Any other build orders floating-point operations
// differently and the closed loop amplifies the last-digit differences (one
// track's max cte can move by tenths of a metre while the averages move by
// a few per cent). There the test checks what the results claim, with these
// stated bounds:
//   - at most one track in ten ends differently (completed or not);
//   - the averages of the Table I columns within 25 %;
//   - a result that met the paper's Table I still meets it.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "agent/adaptive_mpc.h"
#include "agent/policy.h"
#include "common/io.h"
#include "config/config.h"
#include "eval/evaluate.h"
#include "eval/paper_table1.h"
#include "support/golden.h"

namespace pf {
namespace {

struct ShippedEval {
  const char* model;  // folder under models/
  const char* eval;   // its evaluation folder
};

class ShippedModel : public ::testing::TestWithParam<ShippedEval> {};

// Table I of the paper: average cte, worst track's max cte, average |dv|,
// average max |dv|, and every track completed.
bool MeetsTable1(double avg_cte, double worst_max_cte, double avg_dv, double avg_max_dv, int completed,
                 int tracks) {
  const PaperRow paper = PaperTable1Average();
  double paper_worst = 0;
  for (const PaperRow& r : PaperTable1()) paper_worst = std::max(paper_worst, r.max_cte);
  return avg_cte <= paper.avg_cte && worst_max_cte <= paper_worst && avg_dv <= paper.avg_dv &&
         avg_max_dv <= paper.max_dv && completed == tracks;
}

TEST_P(ShippedModel, ReproducesItsCommittedTestTrackResults) {
  const std::string dir = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/" + GetParam().model;
  const std::string eval_dir = dir + "/" + GetParam().eval;
  const std::string text = ReadFile(eval_dir + "/results.json");
  const nlohmann::json want = nlohmann::json::parse(text);
  const test::GoldenArithmetic arithmetic = test::CompareArithmetic(text, eval_dir + "/results.json");
  Config cfg;
  LoadConfigFile(FileExists(eval_dir + "/config.toml") ? eval_dir + "/config.toml" : dir + "/config.toml", &cfg);
  ASSERT_EQ(cfg.Validate(), "");
  // A policy or an adaptive MPC, told the actuator of the evaluation's [policy].
  const std::unique_ptr<Controller> learned = LoadLearnedController(dir + "/policy.safetensors", cfg.policy);
  PathFollowEnv env = MakeEnv(cfg);
  const EvalResult got = EvaluateOnSeeds(*learned, env, cfg.eval, /*keep_log=*/false);
  ASSERT_EQ(got.tracks.size(), want["tracks"].size());
  int ended_otherwise = 0, got_completed = 0, want_completed = 0;
  double got_worst = 0, want_worst = 0;
  for (std::size_t i = 0; i < got.tracks.size(); ++i) {
    const auto& w = want["tracks"][i];
    const TrackResult& g = got.tracks[i];
    const std::string want_end = w["end_reason"].get<std::string>();
    const std::string got_end = EndReasonName(g.metrics.end_reason);
    got_completed += got_end == "path_completed";
    want_completed += want_end == "path_completed";
    got_worst = std::max(got_worst, g.metrics.max_cte);
    want_worst = std::max(want_worst, w["max_cte"].get<double>());
    if (!arithmetic.exact) {
      ended_otherwise += got_end != want_end;
      continue;
    }
    EXPECT_EQ(got_end, want_end) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.avg_cte, w["avg_cte"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.max_cte, w["max_cte"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.avg_abs_dv, w["avg_abs_dv"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.max_abs_dv, w["max_abs_dv"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.completion_pct, w["completion_pct"].get<double>(), 2e-6) << "track " << i + 1;
  }
  if (arithmetic.exact) return;
  const int tracks = static_cast<int>(got.tracks.size());
  EXPECT_LE(ended_otherwise * 10, tracks) << ended_otherwise << " of " << tracks << " tracks ended otherwise";
  const auto& a = want["average"];
  for (const auto& [got_value, key] : {std::pair{got.average.avg_cte, "avg_cte"}, {got.average.max_cte, "max_cte"},
                                       {got.average.avg_abs_dv, "avg_abs_dv"},
                                       {got.average.max_abs_dv, "max_abs_dv"}})
    EXPECT_NEAR(got_value, a[key].get<double>(), 0.25 * a[key].get<double>()) << "average " << key;
  if (MeetsTable1(a["avg_cte"].get<double>(), want_worst, a["avg_abs_dv"].get<double>(),
                  a["max_abs_dv"].get<double>(), want_completed, tracks)) {
    EXPECT_TRUE(MeetsTable1(got.average.avg_cte, got_worst, got.average.avg_abs_dv, got.average.max_abs_dv,
                            got_completed, tracks))
        << "the committed results meet the paper's Table I, this build's do not: avg cte " << got.average.avg_cte
        << ", worst max cte " << got_worst << ", avg |dv| " << got.average.avg_abs_dv << ", avg max |dv| "
        << got.average.max_abs_dv << ", " << got_completed << "/" << tracks << " completed";
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ShippedModel,
                         ::testing::Values(ShippedEval{"default", "eval"}, ShippedEval{"extended", "eval"},
                                           ShippedEval{"robust", "eval"},
                                           ShippedEval{"robust", "eval_delay"},
                                           ShippedEval{"robust", "eval_realistic"},
                                           ShippedEval{"adaptive_mpc", "eval"},
                                           ShippedEval{"adaptive_mpc", "eval_autoware"},
                                           ShippedEval{"adaptive_mpc", "eval_slow_actuator"}),
                         [](const auto& info) {
                           return std::string(info.param.model) + "_" + info.param.eval;
                         });

}  // namespace
}  // namespace pf
