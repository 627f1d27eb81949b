#include "study/falsify.h"

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>

#include <nlohmann/json.hpp>
#include <nlopt.h>

#include "common/error.h"
#include "common/io.h"
#include "common/rng.h"
#include "eval/parallel.h"
#include "eval/results_io.h"
#include "common/json_strict.h"

namespace pf {

namespace {

constexpr std::uint64_t kSeedSpan = 1ULL << 40;  // track seeds: first_seed + [0, 2^40)
// The baseline's seeds come from a stream of their own.
constexpr std::uint64_t kBaselineStream = 0x9E3779B97F4A7C15ULL;

struct Algorithm {
  const char* name;
  nlopt_algorithm id;
};
constexpr Algorithm kAlgorithms[] = {{"bobyqa", NLOPT_LN_BOBYQA},
                                     {"cobyla", NLOPT_LN_COBYLA},
                                     {"neldermead", NLOPT_LN_NELDERMEAD},
                                     {"sbplx", NLOPT_LN_SBPLX}};

const Algorithm* FindAlgorithm(const std::string& name) {
  for (const Algorithm& a : kAlgorithms)
    if (name == a.name) return &a;
  return nullptr;
}

}  // namespace

PathGenParams CandidateGenParams(const PathGenParams& base, const TrackCandidate& c) {
  PathGenParams g = base;
  g.v_avg_min = g.v_avg_max = c.v_avg;
  g.steer_req_max_deg = c.steer_req_max_deg;
  return g;
}

Path CandidatePath(const Config& cfg, const TrackCandidate& c) {
  const PathGenParams g = CandidateGenParams(cfg.path, c);
  if (const std::string err = g.Validate(); !err.empty()) throw Error("falsify: candidate track: " + err);
  return GeneratePath(c.seed, g, cfg.vehicle);
}

bool Failed(const TrackMetrics& m) { return m.end_reason != EndReason::kPathCompleted; }

double Severity(const TrackMetrics& m, double cte_terminate) {
  if (!Failed(m)) return m.max_cte;
  return cte_terminate + (1.0 - std::clamp(m.completion_pct / 100.0, 0.0, 1.0));
}

std::string FalsifyParams::Validate() const {
  // The box holds tracks the generator can make: v_avg and the steering
  // range within the generator's own ranges.
  const RangeTable<PathGenParams>& gen = PathGenParams::Ranges();
  const Range& v_avg = RangeOf(gen, &PathGenParams::v_avg_min);
  const Range& steer = RangeOf(gen, &PathGenParams::steer_req_max_deg);
  const auto box = [](const char* what, double lo, double hi, const char* unit) {
    return lo < hi ? std::string()
                   : std::string("falsify: ") + what + " [" + FormatExact(lo) + ", " + FormatExact(hi) + "] " + unit +
                         " must have lo < hi";
  };
  const std::string checks[] = {
      Range::Closed(10, 1e6).Check("falsify: budget", budget),
      Range::Closed(0.05, 1.0).Check("falsify: screen fraction", screen_fraction),
      Range::Closed(5, 10000).Check("falsify: local evaluations", local_evaluations),
      Range::Closed(0.001, 0.5).Check("falsify: local step", local_step),
      Range::Closed(1e-9, 0.1).Check("falsify: local tolerance", local_tolerance),
      FindAlgorithm(algorithm) ? std::string()
                               : "falsify: unknown algorithm '" + algorithm + "' (bobyqa, cobyla, neldermead, sbplx)",
      v_avg.Check("falsify: v_avg low end", v_avg_lo),
      v_avg.Check("falsify: v_avg high end", v_avg_hi),
      box("v_avg range", v_avg_lo, v_avg_hi, "m/s"),
      steer.Check("falsify: steering range low end", steer_lo_deg),
      steer.Check("falsify: steering range high end", steer_hi_deg),
      box("steering range", steer_lo_deg, steer_hi_deg, "deg"),
      first_seed >= kTestSeedBase && first_seed <= ~0ULL - kSeedSpan
          ? std::string()
          : "falsify: first seed " + std::to_string(first_seed) + " must be a test seed (>= " +
                std::to_string(kTestSeedBase) + ") with 2^40 seeds above it",
      Range::Closed(1, 1000).Check("falsify: keep", keep),
      Range::Closed(1, 64).Check("falsify: threads", threads),
  };
  for (const std::string& err : checks)
    if (!err.empty()) return err;
  return {};
}

void SetBoxFromGenerator(const PathGenParams& gen, FalsifyParams* p) {
  p->v_avg_lo = gen.v_avg_min;
  p->v_avg_hi = gen.v_avg_max;
  p->steer_lo_deg = 0.0;
  p->steer_hi_deg = gen.steer_req_max_deg;
}

const char* PhaseName(FalsifyEpisode::Phase p) {
  switch (p) {
    case FalsifyEpisode::Phase::kBaseline: return "random";
    case FalsifyEpisode::Phase::kScreen: return "screen";
    case FalsifyEpisode::Phase::kLocal: return "local";
  }
  return "?";
}

EpisodeStats SummariseEpisodes(const std::vector<FalsifyEpisode>& episodes) {
  EpisodeStats s;
  s.episodes = static_cast<int>(episodes.size());
  std::set<std::uint64_t> failing;
  std::vector<double> severities;
  for (const FalsifyEpisode& e : episodes) {
    s.failures += e.failed;
    if (e.failed) failing.insert(e.candidate.seed);
    s.worst_severity = std::max(s.worst_severity, e.severity);
    s.worst_max_cte = std::max(s.worst_max_cte, e.metrics.max_cte);
    severities.push_back(e.severity);
  }
  s.distinct_failing_seeds = static_cast<int>(failing.size());
  if (!severities.empty()) {
    const std::size_t mid = severities.size() / 2;
    std::nth_element(severities.begin(), severities.begin() + static_cast<long>(mid), severities.end());
    s.median_severity = severities[mid];
  }
  return s;
}

TrackResult DriveCandidate(const Config& cfg, Controller& driver, const TrackCandidate& c, bool keep_log) {
  PathFollowEnv env = MakeEnv(cfg);
  env.Reset(CandidatePath(cfg, c), c.seed);
  TrackResult t = RunEpisode(env, driver, keep_log);
  t.metrics.seed = c.seed;
  t.path = env.path();
  return t;
}

namespace {

// One worker's driver, built on first use.
class Drivers {
 public:
  Drivers(const DriverFactory& make, int workers) : make_(make), drivers_(static_cast<std::size_t>(workers)) {}
  Controller& operator[](int worker) {
    std::unique_ptr<Controller>& d = drivers_[static_cast<std::size_t>(worker)];
    if (!d) d = make_();
    return *d;
  }

 private:
  const DriverFactory& make_;
  std::vector<std::unique_ptr<Controller>> drivers_;
};

FalsifyEpisode Drive(const Config& cfg, Controller& driver, const TrackCandidate& c, FalsifyEpisode::Phase phase,
                     int search) {
  FalsifyEpisode e;
  e.phase = phase;
  e.search = search;
  e.candidate = c;
  e.metrics = DriveCandidate(cfg, driver, c, false).metrics;
  e.severity = Severity(e.metrics, cfg.env.cte_terminate);
  e.failed = Failed(e.metrics);
  return e;
}

TrackCandidate RandomCandidate(Rng& rng, const FalsifyParams& p) {
  TrackCandidate c;
  c.seed = p.first_seed + rng.Below(kSeedSpan);
  c.v_avg = rng.Uniform(p.v_avg_lo, p.v_avg_hi);
  c.steer_req_max_deg = rng.Uniform(p.steer_lo_deg, p.steer_hi_deg);
  return c;
}

// A local search over the two settings of one seed, in box coordinates
// scaled to [0, 1]^2.
// Counts the episodes driven by every worker and tells the progress callback,
// one call at a time.
class EpisodeTally {
 public:
  EpisodeTally(const FalsifyProgress& progress, int most) : progress_(progress), most_(most) {}
  void Phase(const std::string& name) { phase_ = name; }
  void Add() {
    if (!progress_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    progress_(phase_, ++done_, most_, false);
  }
  void EndPhase() {
    if (progress_) progress_(phase_, done_, most_, true);
  }

 private:
  const FalsifyProgress& progress_;
  int most_;
  int done_ = 0;
  std::string phase_;
  std::mutex mutex_;
};

struct LocalSearch {
  const Config* cfg;
  const FalsifyParams* p;
  Controller* driver;
  std::uint64_t seed;
  int index;
  int max_episodes;
  std::vector<FalsifyEpisode> episodes;
  std::string error;
  nlopt_opt opt = nullptr;
  EpisodeTally* tally = nullptr;

  TrackCandidate At(const double* u) const {
    TrackCandidate c;
    c.seed = seed;
    c.v_avg = p->v_avg_lo + std::clamp(u[0], 0.0, 1.0) * (p->v_avg_hi - p->v_avg_lo);
    c.steer_req_max_deg = p->steer_lo_deg + std::clamp(u[1], 0.0, 1.0) * (p->steer_hi_deg - p->steer_lo_deg);
    return c;
  }
};

// NLopt calls the objective from C: an episode's error is kept, the
// optimiser stopped, and the error rethrown by RunLocalSearch.
double LocalObjective(unsigned /*n*/, const double* u, double* /*grad*/, void* data) {
  auto* s = static_cast<LocalSearch*>(data);
  try {
    s->episodes.push_back(Drive(*s->cfg, *s->driver, s->At(u), FalsifyEpisode::Phase::kLocal, s->index));
    s->tally->Add();
    return s->episodes.back().severity;
  } catch (const Error& e) {
    s->error = e.what();
    nlopt_force_stop(s->opt);
    return 0.0;
  }
}

void RunLocalSearch(LocalSearch* s, const TrackCandidate& start) {
  const Algorithm* algo = FindAlgorithm(s->p->algorithm);
  s->opt = nlopt_create(algo->id, 2);
  if (!s->opt) throw Error("falsify: NLopt could not create its " + s->p->algorithm + " optimiser");
  struct Destroy {
    nlopt_opt opt;
    ~Destroy() { nlopt_destroy(opt); }
  } guard{s->opt};
  const double lower[2] = {0.0, 0.0}, upper[2] = {1.0, 1.0};
  const double step[2] = {s->p->local_step, s->p->local_step};
  double u[2] = {(start.v_avg - s->p->v_avg_lo) / (s->p->v_avg_hi - s->p->v_avg_lo),
                 (start.steer_req_max_deg - s->p->steer_lo_deg) / (s->p->steer_hi_deg - s->p->steer_lo_deg)};
  nlopt_set_lower_bounds(s->opt, lower);
  nlopt_set_upper_bounds(s->opt, upper);
  nlopt_set_initial_step(s->opt, step);
  nlopt_set_max_objective(s->opt, LocalObjective, s);
  nlopt_set_maxeval(s->opt, s->max_episodes);
  nlopt_set_xtol_abs1(s->opt, s->p->local_tolerance);
  double best = 0.0;
  nlopt_optimize(s->opt, u, &best);  // its status only says why it stopped; the episodes are what counts
  s->opt = nullptr;
  if (!s->error.empty()) throw Error(s->error);
}

// The worst episode of each seed, worst first (ties: the earlier episode).
std::vector<FalsifyEpisode> RankBySeed(const std::vector<FalsifyEpisode>& episodes, int keep) {
  std::map<std::uint64_t, std::size_t> worst;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    auto [it, inserted] = worst.emplace(episodes[i].candidate.seed, i);
    if (!inserted && episodes[i].severity > episodes[it->second].severity) it->second = i;
  }
  std::vector<std::size_t> order;
  for (const auto& [seed, i] : worst) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return episodes[a].severity != episodes[b].severity ? episodes[a].severity > episodes[b].severity : a < b;
  });
  std::vector<FalsifyEpisode> ranked;
  for (std::size_t k = 0; k < order.size() && static_cast<int>(k) < keep; ++k) ranked.push_back(episodes[order[k]]);
  return ranked;
}

}  // namespace

FalsifyResult Falsify(const Config& cfg, const DriverFactory& make_driver, const FalsifyParams& params,
                      const FalsifyProgress& progress) {
  if (const std::string err = params.Validate(); !err.empty()) throw Error(err);
  FalsifyResult r;
  r.params = params;
  Drivers drivers(make_driver, params.threads);
  r.controller = drivers[0].name();

  // 1. Screening.
  Rng rng(params.seed);
  const int screens = std::max(1, static_cast<int>(std::lround(params.screen_fraction * params.budget)));
  std::vector<TrackCandidate> screen_candidates;
  for (int i = 0; i < screens; ++i) screen_candidates.push_back(RandomCandidate(rng, params));
  r.search.resize(static_cast<std::size_t>(screens));
  EpisodeTally tally(progress, 2 * params.budget);
  tally.Phase("screening");
  ParallelFor(r.search.size(), params.threads, [&](std::size_t i, int w) {
    r.search[i] = Drive(cfg, drivers[w], screen_candidates[i], FalsifyEpisode::Phase::kScreen, -1);
    tally.Add();
  });
  tally.EndPhase();

  // 2. Local searches from the worst screened seeds, then from fresh random
  // candidates if the budget allows more searches than there are seeds.
  const int remaining = params.budget - screens;
  const int searches = (remaining + params.local_evaluations - 1) / params.local_evaluations;
  const std::vector<FalsifyEpisode> screened_ranking = RankBySeed(r.search, searches);
  std::vector<TrackCandidate> starts;
  for (const FalsifyEpisode& e : screened_ranking) starts.push_back(e.candidate);
  while (static_cast<int>(starts.size()) < searches) starts.push_back(RandomCandidate(rng, params));
  std::vector<LocalSearch> locals(starts.size());
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const int used = static_cast<int>(k) * params.local_evaluations;
    locals[k] = LocalSearch{&cfg, &params, nullptr, starts[k].seed, static_cast<int>(k),
                            std::min(params.local_evaluations, remaining - used), {}, {}, nullptr};
  }
  tally.Phase("local searches");
  ParallelFor(locals.size(), params.threads, [&](std::size_t k, int w) {
    locals[k].driver = &drivers[w];
    locals[k].tally = &tally;
    RunLocalSearch(&locals[k], starts[k]);
  });
  for (LocalSearch& s : locals) r.search.insert(r.search.end(), s.episodes.begin(), s.episodes.end());
  tally.EndPhase();

  // 3. The baseline: the configured generator's own tracks. The steering
  // range is the configured one and v_avg is the generator's first draw, so
  // each candidate's path is exactly GeneratePath(seed, cfg.path).
  Rng baseline_rng(params.seed ^ kBaselineStream);
  std::vector<TrackCandidate> baseline_candidates;
  for (int i = 0; i < params.budget; ++i) {
    TrackCandidate c;
    c.seed = params.first_seed + baseline_rng.Below(kSeedSpan);
    Rng generator(c.seed);
    c.v_avg = generator.Uniform(cfg.path.v_avg_min, cfg.path.v_avg_max);
    c.steer_req_max_deg = cfg.path.steer_req_max_deg;
    baseline_candidates.push_back(c);
  }
  r.baseline.resize(baseline_candidates.size());
  tally.Phase("random tracks");
  ParallelFor(r.baseline.size(), params.threads, [&](std::size_t i, int w) {
    r.baseline[i] = Drive(cfg, drivers[w], baseline_candidates[i], FalsifyEpisode::Phase::kBaseline, -1);
    tally.Add();
  });
  tally.EndPhase();

  r.ranked = RankBySeed(r.search, params.keep);
  return r;
}

namespace {

std::string F(double v, int decimals) { return FormatFixed(v, decimals); }

std::string RankFile(std::size_t rank, const char* what) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "tracks/rank_%02zu_%s.csv", rank + 1, what);
  return buf;
}

std::string EpisodeColumns() {
  return "seed,v_avg,steer_req_max_deg,severity,failed,end_reason,completion_pct,max_cte,avg_cte,steps";
}

std::string EpisodeCells(const FalsifyEpisode& e) {
  const TrackMetrics& m = e.metrics;
  return std::to_string(e.candidate.seed) + "," + FormatExact(e.candidate.v_avg) + "," +
         FormatExact(e.candidate.steer_req_max_deg) + "," + F(e.severity, 6) + "," + (e.failed ? "1" : "0") + "," +
         EndReasonName(m.end_reason) + "," + F(m.completion_pct, 3) + "," + F(m.max_cte, 6) + "," +
         F(m.avg_cte, 6) + "," + std::to_string(m.steps);
}

nlohmann::ordered_json StatsJson(const EpisodeStats& s) {
  return {{"episodes", s.episodes},
          {"failures", s.failures},
          {"failure_rate", s.failure_rate()},
          {"distinct_failing_seeds", s.distinct_failing_seeds},
          {"worst_severity", s.worst_severity},
          {"median_severity", s.median_severity},
          {"worst_max_cte", s.worst_max_cte}};
}

std::string StatsRow(const std::string& label, const EpisodeStats& s) {
  return "| " + label + " | " + std::to_string(s.episodes) + " | " + std::to_string(s.failures) + " | " +
         F(100.0 * s.failure_rate(), 2) + " % | " + std::to_string(s.distinct_failing_seeds) + " | " +
         F(s.worst_max_cte, 3) + " | " + F(s.median_severity, 3) + " | " + F(s.worst_severity, 3) + " |\n";
}

}  // namespace

std::string FalsifyRankedCsv(const FalsifyResult& r) {
  std::string out = "rank," + EpisodeColumns() + ",phase,path_file,trace_file\n";
  for (std::size_t k = 0; k < r.ranked.size(); ++k)
    out += std::to_string(k + 1) + "," + EpisodeCells(r.ranked[k]) + "," + PhaseName(r.ranked[k].phase) + "," +
           RankFile(k, "path") + "," + RankFile(k, "trace") + "\n";
  return out;
}

std::string FalsifyEpisodesCsv(const FalsifyResult& r) {
  std::string out = "phase,search," + EpisodeColumns() + "\n";
  for (const auto* list : {&r.search, &r.baseline})
    for (const FalsifyEpisode& e : *list)
      out += std::string(PhaseName(e.phase)) + "," + (e.search >= 0 ? std::to_string(e.search) : "") + "," +
             EpisodeCells(e) + "\n";
  return out;
}

std::string FalsifyJson(const FalsifyResult& r) {
  const FalsifyParams& p = r.params;
  nlohmann::ordered_json j;
  j["controller"] = r.controller;
  j["params"] = {{"budget", p.budget},
                 {"seed", p.seed},
                 {"screen_fraction", p.screen_fraction},
                 {"local_evaluations", p.local_evaluations},
                 {"algorithm", p.algorithm},
                 {"local_step", p.local_step},
                 {"local_tolerance", p.local_tolerance},
                 {"v_avg", {p.v_avg_lo, p.v_avg_hi}},
                 {"steer_req_max_deg", {p.steer_lo_deg, p.steer_hi_deg}},
                 {"first_seed", p.first_seed},
                 {"keep", p.keep}};
  j["search"] = StatsJson(SummariseEpisodes(r.search));
  j["random_tracks"] = StatsJson(SummariseEpisodes(r.baseline));
  nlohmann::ordered_json ranked = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < r.ranked.size(); ++k) {
    const FalsifyEpisode& e = r.ranked[k];
    ranked.push_back({{"rank", k + 1},
                      {"seed", e.candidate.seed},
                      {"v_avg", e.candidate.v_avg},
                      {"steer_req_max_deg", e.candidate.steer_req_max_deg},
                      {"severity", e.severity},
                      {"failed", e.failed},
                      {"end_reason", EndReasonName(e.metrics.end_reason)},
                      {"completion_pct", e.metrics.completion_pct},
                      {"max_cte", e.metrics.max_cte},
                      {"avg_cte", e.metrics.avg_cte},
                      {"phase", PhaseName(e.phase)},
                      {"path_file", RankFile(k, "path")},
                      {"trace_file", RankFile(k, "trace")}});
  }
  j["ranked"] = ranked;
  return DumpJson(j, 2) + "\n";
}

std::string FalsifyMarkdown(const FalsifyResult& r) {
  const FalsifyParams& p = r.params;
  int screens = 0;
  for (const FalsifyEpisode& e : r.search) screens += e.phase == FalsifyEpisode::Phase::kScreen;
  std::set<int> searches;
  for (const FalsifyEpisode& e : r.search)
    if (e.search >= 0) searches.insert(e.search);
  std::string out = "Falsification of " + r.controller + ": " + std::to_string(r.search.size()) +
                    " episodes of search (" + std::to_string(screens) + " random candidates, " +
                    std::to_string(searches.size()) + " local searches with " + p.algorithm + ") over v_avg in [" +
                    FormatExact(p.v_avg_lo) + ", " + FormatExact(p.v_avg_hi) + "] m/s and steering range in [" +
                    FormatExact(p.steer_lo_deg) + ", " + FormatExact(p.steer_hi_deg) + "] deg, against " +
                    std::to_string(r.baseline.size()) + " random tracks of the configured generator (seed " +
                    std::to_string(p.seed) + ").\n\n";
  out += "| | episodes | failures | failure rate | failing seeds | worst max cte [m] | median severity | worst severity |\n";
  out += "|:---|---:|---:|---:|---:|---:|---:|---:|\n";
  out += StatsRow("search", SummariseEpisodes(r.search));
  out += StatsRow("random tracks", SummariseEpisodes(r.baseline));
  out += "\nWorst tracks found, one per seed (severity: max cte [m] of a completed track; a failure scores "
         "env.cte_terminate + the share of the path not reached):\n\n";
  out += "| rank | seed | v_avg [m/s] | steering range [deg] | end | completion [%] | max cte [m] | severity |\n";
  out += "|---:|---:|---:|---:|:---|---:|---:|---:|\n";
  for (std::size_t k = 0; k < r.ranked.size(); ++k) {
    const FalsifyEpisode& e = r.ranked[k];
    out += "| " + std::to_string(k + 1) + " | " + std::to_string(e.candidate.seed) + " | " + F(e.candidate.v_avg, 3) +
           " | " + F(e.candidate.steer_req_max_deg, 3) + " | " + EndReasonName(e.metrics.end_reason) + " | " +
           F(e.metrics.completion_pct, 1) + " | " + F(e.metrics.max_cte, 3) + " | " + F(e.severity, 3) + " |\n";
  }
  return out;
}

void WriteFalsify(const FalsifyResult& r, const Config& cfg, const DriverFactory& make_driver,
                  const std::string& dir) {
  MakeDirs(dir + "/tracks");
  std::unique_ptr<Controller> driver = make_driver();
  for (std::size_t k = 0; k < r.ranked.size(); ++k) {
    const TrackResult t = DriveCandidate(cfg, *driver, r.ranked[k].candidate, true);
    SavePathCsv(t.path, dir + "/" + RankFile(k, "path"));
    WriteFileAtomic(dir + "/" + RankFile(k, "trace"), TrackLogCsv(t));
  }
  WriteFileAtomic(dir + "/falsify.csv", FalsifyRankedCsv(r));
  WriteFileAtomic(dir + "/episodes.csv", FalsifyEpisodesCsv(r));
  WriteFileAtomic(dir + "/falsify.md", FalsifyMarkdown(r));
  WriteFileAtomic(dir + "/falsify.json", FalsifyJson(r));  // last: the folder is complete
}

void ClearFalsify(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  RemoveRegularFile(dir + "/falsify.json");
  for (const char* f : {"/falsify.csv", "/episodes.csv", "/falsify.md"}) RemoveRegularFile(dir + f);
  for (const fs::directory_entry& e : fs::directory_iterator(dir + "/tracks", ec))
    if (e.path().filename().string().rfind("rank_", 0) == 0 && e.path().extension() == ".csv") RemoveRegularFile(e.path().string());
}

}  // namespace pf
