#include "study/domain.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/io.h"
#include "common/csv.h"

namespace pf {
namespace {

DomainParams TinyGrid() {
  DomainParams p;
  p.v_avg = {6, 22};
  p.steer_deg = {5, 45};
  p.magnitudes = {0.0, 0.3};
  p.tracks_per_cell = 2;
  return p;
}

TEST(DomainCellConfig, SetsTheCellsGeneratorAndAxis) {
  const Config base;
  const Config c = DomainCellConfig(base, TinyGrid(), 12.0, 25.0, 0.3);
  EXPECT_EQ(c.path.v_avg_min, 12.0);
  EXPECT_EQ(c.path.v_avg_max, 12.0);
  EXPECT_EQ(c.path.steer_req_max_deg, 25.0);
  EXPECT_EQ(c.perturb.action_delay, 0.3);
  DomainParams bad = TinyGrid();
  bad.axis = "perturb.no_such_key";
  try {
    DomainCellConfig(base, bad, 12.0, 25.0, 0.3);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("perturb.no_such_key"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("v_avg 12"), std::string::npos) << e.what();
  }
  bad.axis = "perturb.action_delay";
  EXPECT_THROW(DomainCellConfig(base, bad, 12.0, 25.0, -1.0), Error);  // a negative dead time
}

TEST(DomainParams, RejectsBadGrids) {
  EXPECT_EQ(DomainParams{}.Validate(), "");
  DomainParams p;
  p.v_avg = {};
  EXPECT_NE(p.Validate().find("v_avg"), std::string::npos);
  p = DomainParams{};
  p.steer_deg = {90};
  EXPECT_NE(p.Validate().find("steering"), std::string::npos);
  p = DomainParams{};
  p.first_seed = 5;
  EXPECT_NE(p.Validate().find("first_seed"), std::string::npos);
  p = DomainParams{};
  p.axis.clear();
  EXPECT_NE(p.Validate().find("one magnitude"), std::string::npos);
}

TEST(Domain, HarderCellsCompleteLessAndTheResultsDoNotDependOnThreads) {
  const Config base;
  DomainParams p = TinyGrid();
  const std::vector<Entrant> entrants = DomainEntrants({"pure_pursuit", "stanley"}, {}, false);
  const DomainResult r = RunDomain(base, entrants, p);
  ASSERT_EQ(r.cells.size(), 2u * 2u * 2u * 2u);
  // Easiest cell (slow, straight, no delay) against the hardest (fast, curvy, delayed).
  for (std::size_t e = 0; e < 2; ++e) {
    const DomainCell& easy = r.cells[e];
    const DomainCell& hard = r.cells[r.cells.size() - 2 + e];
    EXPECT_EQ(easy.v_avg, 6.0);
    EXPECT_EQ(hard.v_avg, 22.0);
    EXPECT_EQ(hard.steer_deg, 45.0);
    EXPECT_EQ(hard.magnitude, 0.3);
    EXPECT_EQ(CompletedTracks(easy.result), 2) << r.entrants[e];
    EXPECT_LT(CompletedTracks(hard.result), 2) << r.entrants[e];
    EXPECT_GT(hard.result.average.avg_cte, easy.result.average.avg_cte) << r.entrants[e];
  }
  p.threads = 1;
  EXPECT_EQ(DomainCsv(r), DomainCsv(RunDomain(base, entrants, p)));
  const std::string dir = testing::TempDir() + "/domain_write";
  std::filesystem::remove_all(dir);
  WriteDomain(r, "mpc", dir);
  EXPECT_EQ(ReadCsv(dir + "/domain.csv").rows.size(), r.cells.size());
  for (const char* f : {"domain_completion_1", "domain_completion_2", "domain_cte_1", "domain_cte_2"})
    EXPECT_TRUE(FileExists(dir + "/figures/" + f + ".svg")) << f;
  EXPECT_TRUE(FileExists(dir + "/domain.md"));
}

TEST(ShieldShortfall, CountsTracksTheFallbackCompletesAndTheShieldDoesNot) {
  DomainResult r;
  r.entrants = {"mpc", "policy:x+shield"};
  auto cell = [](std::size_t entrant, std::vector<EndReason> ends) {
    DomainCell c;
    c.entrant = entrant;
    for (EndReason e : ends) {
      TrackResult t;
      t.metrics.end_reason = e;
      c.result.tracks.push_back(t);
    }
    return c;
  };
  const EndReason ok = EndReason::kPathCompleted, bad = EndReason::kCteExceeded;
  r.cells = {cell(0, {ok, ok}), cell(1, {ok, bad}),    // one shortfall
             cell(0, {bad, ok}), cell(1, {ok, ok}),    // the shield does better: none
             cell(0, {bad, bad}), cell(1, {bad, bad})};  // neither: none
  EXPECT_EQ(ShieldShortfall(r, "policy:x+shield", "mpc"), 1);
  EXPECT_EQ(ShieldShortfall(r, "policy:x+shield", "stanley"), -1);
}

}  // namespace
}  // namespace pf
