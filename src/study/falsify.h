// Falsification (docs/safety.md, "Falsification"): a search for the tracks
// on which a controller fails — ends the episode early — or strays furthest
// from the path.
//
// A candidate track is a track seed plus two generator settings: the path's
// average reference speed v_avg (path.v_avg_min = path.v_avg_max = v_avg)
// and the range of the generator's steering requests (path.steer_req_max_deg).
// For a fixed seed the random draws are the same, so the path changes
// continuously with the two settings and a local derivative-free optimiser
// (NLopt: BOBYQA, COBYLA, Nelder-Mead or Subplex, within bounds) can climb
// towards worse tracks; the seed is discrete and is chosen by a random
// screening. The search:
//   1. screening: screen_fraction of the budget on random candidates
//      (random seed, random settings in the box);
//   2. local searches: from the worst screened candidates (one per seed),
//      each search varies the settings of its seed for local_evaluations
//      episodes, until the budget is spent.
// A baseline drives as many tracks of the configured generator (random
// seeds, v_avg drawn by the generator itself, the configured steering
// range), which says how rare a failure is among random tracks.
//
// Every episode is a pure function of its candidate and the config, the
// screening and the start points a function of params.seed, and each local
// search runs on its own; the results do not depend on the thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "control/controller.h"
#include "eval/evaluate.h"

namespace pf {

struct TrackCandidate {
  std::uint64_t seed = 0;          // track seed
  double v_avg = 0.0;              // [m/s] the path's average reference speed
  double steer_req_max_deg = 0.0;  // [deg] range of the generator's steering requests
};

// The generator settings of a candidate: `base` with v_avg fixed and the
// candidate's steering range.
PathGenParams CandidateGenParams(const PathGenParams& base, const TrackCandidate& c);

// The path of a candidate under cfg (its generator, vehicle and speed cap).
Path CandidatePath(const Config& cfg, const TrackCandidate& c);

// How bad an episode was, the quantity the search maximises: the max cte
// [m] of a completed episode; an episode that ended early scores
// cte_terminate + the share of the path it did not reach, so every failure
// ranks above every completed track and an earlier failure above a later one.
double Severity(const TrackMetrics& m, double cte_terminate);

bool Failed(const TrackMetrics& m);  // ended before the path's end

struct FalsifyParams {
  int budget = 2000;                // episodes of the search; the baseline drives as many
  std::uint64_t seed = 0;           // the search's own seed: the same seed gives the same finds
  double screen_fraction = 0.5;     // share of the budget on random candidates
  int local_evaluations = 15;       // episodes per local search
  std::string algorithm = "sbplx";   // NLopt's local optimiser: bobyqa, cobyla, neldermead, sbplx
  double local_step = 0.25;         // first step of a local search, share of the box's width
  double local_tolerance = 1e-3;    // a local search ends when its steps are below this share of the box
  // The box searched: v_avg and the steering range (the configured
  // generator's support by default, so every candidate is a track the
  // generator can produce; each end within the generator's range of
  // path.v_avg_min and path.steer_req_max_deg, lo < hi).
  double v_avg_lo = 3.0, v_avg_hi = 20.0;       // [m/s]
  double steer_lo_deg = 0.0, steer_hi_deg = 30.0;  // [deg]
  // Track seeds are drawn from [first_seed, first_seed + 2^40): test seeds,
  // never those of training, past the 10 000 test tracks of eval.
  std::uint64_t first_seed = 1'000'000'000'000ULL + 1'000'000'000ULL;
  int keep = 10;                    // worst tracks (one per seed) saved
  int threads = 2;                  // worker threads; the results do not depend on it

  // "" if valid, else "falsify: <what> = <value>: must be ..." (the ranges
  // beside the checks, in falsify.cc).
  std::string Validate() const;
};

// The box of the configured generator: v_avg in [path.v_avg_min,
// path.v_avg_max], steering range in [0, path.steer_req_max_deg].
void SetBoxFromGenerator(const PathGenParams& gen, FalsifyParams* p);

// One episode of the search or the baseline.
struct FalsifyEpisode {
  enum class Phase { kBaseline, kScreen, kLocal };
  Phase phase = Phase::kScreen;
  int search = -1;                  // index of the local search (kLocal), else -1
  TrackCandidate candidate;
  TrackMetrics metrics;
  double severity = 0.0;
  bool failed = false;
};
const char* PhaseName(FalsifyEpisode::Phase p);

// What a set of episodes shows.
struct EpisodeStats {
  int episodes = 0, failures = 0, distinct_failing_seeds = 0;
  double worst_severity = 0.0, median_severity = 0.0, worst_max_cte = 0.0;
  double failure_rate() const { return episodes > 0 ? static_cast<double>(failures) / episodes : 0.0; }
};
EpisodeStats SummariseEpisodes(const std::vector<FalsifyEpisode>& episodes);

struct FalsifyResult {
  FalsifyParams params;
  std::string controller;
  std::vector<FalsifyEpisode> search;    // screening, then the local searches in order
  std::vector<FalsifyEpisode> baseline;  // the configured generator's random tracks
  // The worst episode of each seed of the search, worst first, at most params.keep.
  std::vector<FalsifyEpisode> ranked;
};

// Builds a fresh driver for a worker (each worker drives its own).
using DriverFactory = std::function<std::unique_ptr<Controller>()>;
// Told after every episode (from one thread at a time): the phase's name
// ("screening", "local searches", "random tracks"), the episodes driven so
// far and the most there can be (2 x budget: the search and the baseline; a
// local search that converges early drives fewer); `phase_done` is true for
// the last call of a phase.
using FalsifyProgress = std::function<void(const std::string& phase, int done, int most, bool phase_done)>;

// Runs the search and the baseline. Throws pf::Error on invalid params.
FalsifyResult Falsify(const Config& cfg, const DriverFactory& make_driver, const FalsifyParams& params,
                      const FalsifyProgress& progress = nullptr);

// The episode of a candidate: the env of cfg on its path (noise seeded by
// the track seed), with or without the per-step log.
TrackResult DriveCandidate(const Config& cfg, Controller& driver, const TrackCandidate& c, bool keep_log);

std::string FalsifyRankedCsv(const FalsifyResult& r);  // rank, candidate, metrics, files
std::string FalsifyEpisodesCsv(const FalsifyResult& r);  // every episode, search and baseline
std::string FalsifyJson(const FalsifyResult& r);
std::string FalsifyMarkdown(const FalsifyResult& r);     // the search against the baseline, the ranking

// Writes falsify.{csv,json,md}, episodes.csv and, per ranked track,
// tracks/rank_NN_path.csv (x,y,v_ref; `pathfollow eval --path` drives it)
// and tracks/rank_NN_trace.csv (the per-step log of its episode).
// Before a folder is written again: an earlier search's files, falsify.json
// (written last, the folder's completion file) first.
void ClearFalsify(const std::string& dir);

void WriteFalsify(const FalsifyResult& r, const Config& cfg, const DriverFactory& make_driver,
                  const std::string& dir);

}  // namespace pf
