#include "study/falsify.h"

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "agent/policy.h"
#include "common/io.h"
#include "common/rng.h"
#include "config/controller_factory.h"
#include "common/csv.h"

namespace pf {
namespace {

const std::string kPolicy = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors";

DriverFactory PolicyDriver(const Config& cfg) {
  return [&cfg] { return std::make_unique<PolicyController>(kPolicy, cfg.policy); };
}

TEST(FalsifySeverity, FailuresRankAboveCompletedTracksAndEarlierFailuresHigher) {
  TrackMetrics done;
  done.end_reason = EndReason::kPathCompleted;
  done.max_cte = 1.9;
  done.completion_pct = 100.0;
  TrackMetrics late = done, early = done;
  late.end_reason = early.end_reason = EndReason::kCteExceeded;
  late.completion_pct = 90.0;
  early.completion_pct = 10.0;
  EXPECT_DOUBLE_EQ(Severity(done, 2.0), 1.9);
  EXPECT_FALSE(Failed(done));
  EXPECT_TRUE(Failed(late));
  EXPECT_GT(Severity(late, 2.0), Severity(done, 2.0));
  EXPECT_GT(Severity(early, 2.0), Severity(late, 2.0));
  TrackMetrics timed_out = done;
  timed_out.end_reason = EndReason::kTimeLimit;
  EXPECT_TRUE(Failed(timed_out));
}

TEST(FalsifyCandidate, TheGeneratorsOwnDrawGivesTheGeneratorsPath) {
  // The baseline's claim: v_avg fixed at the generator's first draw and the
  // configured steering range reproduce GeneratePath exactly.
  const Config cfg;
  const std::uint64_t seed = 1'000'000'000'123ULL;
  TrackCandidate c{seed, Rng(seed).Uniform(cfg.path.v_avg_min, cfg.path.v_avg_max), cfg.path.steer_req_max_deg};
  const Path a = CandidatePath(cfg, c), b = GeneratePath(seed, cfg.path, cfg.vehicle);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.v_ref, b.v_ref);
  // A straighter, slower variant of the same seed is another path.
  c.steer_req_max_deg = 10.0;
  EXPECT_NE(CandidatePath(cfg, c).y, b.y);
}

TEST(FalsifyParams, RejectsBadSettingsNamingThem) {
  FalsifyParams ok;
  EXPECT_EQ(ok.Validate(), "");
  auto problem = [](auto edit) {
    FalsifyParams p;
    edit(p);
    return p.Validate();
  };
  EXPECT_NE(problem([](FalsifyParams& p) { p.budget = 5; }).find("budget"), std::string::npos);
  EXPECT_NE(problem([](FalsifyParams& p) { p.algorithm = "cmaes"; }).find("cmaes"), std::string::npos);
  EXPECT_NE(problem([](FalsifyParams& p) { p.v_avg_lo = p.v_avg_hi; }).find("v_avg"), std::string::npos);
  EXPECT_NE(problem([](FalsifyParams& p) { p.steer_hi_deg = 95; }).find("steering"), std::string::npos);
  EXPECT_NE(problem([](FalsifyParams& p) { p.first_seed = 7; }).find("test seed"), std::string::npos);
  EXPECT_NE(problem([](FalsifyParams& p) { p.screen_fraction = 0.0; }).find("screen"), std::string::npos);
}

// The search on a tiny budget: better than the median random track, and the
// same finds for the same seed whatever the thread count.
TEST(Falsify, OnATinyBudgetFindsATrackWorseThanTheMedianRandomTrackReproducibly) {
  const Config cfg;
  FalsifyParams p;
  SetBoxFromGenerator(cfg.path, &p);
  p.budget = 40;
  p.local_evaluations = 14;
  p.seed = 3;
  p.threads = 2;
  const FalsifyResult a = Falsify(cfg, PolicyDriver(cfg), p);
  ASSERT_FALSE(a.ranked.empty());
  EXPECT_EQ(a.baseline.size(), 40u);
  EXPECT_LE(a.search.size(), 40u);
  const EpisodeStats random = SummariseEpisodes(a.baseline);
  EXPECT_GT(a.ranked.front().severity, random.median_severity);
  for (std::size_t k = 1; k < a.ranked.size(); ++k) {
    EXPECT_GE(a.ranked[k - 1].severity, a.ranked[k].severity);
    EXPECT_NE(a.ranked[k - 1].candidate.seed, a.ranked[k].candidate.seed);
  }
  for (const FalsifyEpisode& e : a.search) {
    EXPECT_GE(e.candidate.v_avg, p.v_avg_lo);
    EXPECT_LE(e.candidate.v_avg, p.v_avg_hi);
    EXPECT_GE(e.candidate.steer_req_max_deg, p.steer_lo_deg);
    EXPECT_LE(e.candidate.steer_req_max_deg, p.steer_hi_deg);
  }
  p.threads = 1;
  const FalsifyResult b = Falsify(cfg, PolicyDriver(cfg), p);
  EXPECT_EQ(FalsifyEpisodesCsv(a), FalsifyEpisodesCsv(b));
  EXPECT_EQ(FalsifyRankedCsv(a), FalsifyRankedCsv(b));
  p.seed = 4;
  EXPECT_NE(FalsifyEpisodesCsv(a), FalsifyEpisodesCsv(Falsify(cfg, PolicyDriver(cfg), p)));
}

TEST(Falsify, SavedTracksDriveAsFoundThroughThePathFile) {
  const Config cfg;
  FalsifyParams p;
  SetBoxFromGenerator(cfg.path, &p);
  p.budget = 12;
  p.local_evaluations = 5;
  p.keep = 2;
  const DriverFactory make = [&cfg] { return MakeController("stanley", cfg); };
  const FalsifyResult r = Falsify(cfg, make, p);
  ASSERT_EQ(r.ranked.size(), 2u);
  const std::string dir = testing::TempDir() + "/falsify_write";
  std::filesystem::remove_all(dir);
  WriteFalsify(r, cfg, make, dir);
  const Csv ranked = ReadCsv(dir + "/falsify.csv");
  ASSERT_EQ(ranked.rows.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const Path path = LoadPathCsv(dir + "/tracks/rank_0" + std::to_string(k + 1) + "_path.csv");
    PathFollowEnv env = MakeEnv(cfg);
    auto driver = make();
    const EvalResult again = EvaluateOnPath(*driver, env, path, false);
    EXPECT_EQ(again.tracks[0].metrics.max_cte, r.ranked[k].metrics.max_cte) << "rank " << k + 1;
    EXPECT_EQ(again.tracks[0].metrics.end_reason, r.ranked[k].metrics.end_reason) << "rank " << k + 1;
    const Csv trace = ReadCsv(dir + "/tracks/rank_0" + std::to_string(k + 1) + "_trace.csv");
    EXPECT_EQ(static_cast<int>(trace.rows.size()), r.ranked[k].metrics.steps);
  }
  EXPECT_TRUE(FileExists(dir + "/falsify.json"));
  EXPECT_TRUE(FileExists(dir + "/falsify.md"));
  EXPECT_EQ(ReadCsv(dir + "/episodes.csv").rows.size(), r.search.size() + r.baseline.size());
}

}  // namespace
}  // namespace pf
