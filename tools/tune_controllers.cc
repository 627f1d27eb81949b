// Tuning and measuring tool for the classical controllers (pure pursuit,
// Stanley, MPC). Built and run by scripts/tune_controllers.sh against the
// pathfollow_core library; see docs/controllers.md for how its results were
// used.
//
//   tune_controllers eval  CTRL [--seeds FIRST N] [--threads T] [key=value ...]
//       drives CTRL over the training tracks FIRST..FIRST+N-1 (default 0..49)
//       and prints per-track metrics, their average and the Act timing.
//   tune_controllers tune  CTRL [--seeds FIRST N] [--threads T] [--rounds R]
//                          [key=value ...] [--free k1,k2,...]
//       coordinate search (multiplicative steps x2, x1.4, x1.1 ... per key)
//       over the keys named by --free, starting from the defaults with the
//       key=value overrides, minimising the objective below on training
//       tracks; refuses seeds >= 1e12 (the test tracks).
//   tune_controllers test  CTRL [key=value ...]
//       reports (never tunes) on the 10 test tracks through the evaluation
//       harness (EvaluateOnSeeds), the numbers quoted in docs/controllers.md.
//
// Objective (lower is better), per training track, averaged:
//   avg_cte + 0.05 * avg|dv| + 10 * (1 - completion) + (0.5 if not completed)
// so that completing every track dominates, then cross-track error, then
// speed.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <variant>

#include "common/error.h"
#include "config/config.h"
#include "config/controller_factory.h"
#include "eval/evaluate.h"

using namespace pf;

namespace {

// The controller's settings are its registry section's keys of the run
// config (config/controller_factory.h), so this tool tunes exactly what
// `--set SECTION.KEY=VALUE` sets, with the same ranges.
using AllParams = Config;

std::string SectionOf(const std::string& ctrl) {
  for (const ControllerEntry& e : ControllerRegistry())
    if (e.name == ctrl) return e.section;
  MakeController(ctrl, Config{});  // throws, listing the known names
  return {};
}

// The tunable (floating-point) keys of the controller's section, name -> pointer.
std::map<std::string, std::function<double*(AllParams&)>> Keys(const std::string& ctrl) {
  std::map<std::string, std::function<double*(AllParams&)>> m;
  const std::string section = SectionOf(ctrl);
  for (const ConfigField& f : ConfigFields()) {
    if (f.section != section) continue;
    Config probe;
    if (!std::holds_alternative<double*>(f.ref(probe))) continue;
    m[f.key] = [f](AllParams& a) { return std::get<double*>(f.ref(a)); };
  }
  return m;
}

// Other keys (integers such as mpc.horizon) go through the config's own parser.
bool SetIntKey(AllParams& a, const std::string& ctrl, const std::string& key, const std::string& value) {
  try {
    ApplyOverride(SectionOf(ctrl) + "." + key + "=" + value, &a);
  } catch (const Error&) {
    return false;
  }
  return true;
}

std::unique_ptr<Controller> Make(const std::string& ctrl, const AllParams& a) {
  if (const std::string err = a.Validate(); !err.empty()) throw Error(err);
  return MakeController(ctrl, a);
}

struct Summary {
  std::vector<TrackMetrics> tracks;
  TrackMetrics avg;
  double objective = 0.0;
  double act_median = 0.0, act_max = 0.0;
  int failures = 0;
  std::vector<double> max_cte_before_last;  // per track, without the final step
};

double TrackObjective(const TrackMetrics& m) {
  return m.avg_cte + 0.05 * m.avg_abs_dv + 10.0 * (1.0 - m.completion_pct / 100.0) +
         (m.completion_pct < 100.0 ? 0.5 : 0.0);
}

Summary Run(const std::string& ctrl, const AllParams& a, std::uint64_t first, int n, int threads) {
  if (first + static_cast<std::uint64_t>(n) > kTestSeedBase)
    throw Error("tuning and eval use training seeds only (below 1e12)");
  Make(ctrl, a);  // throws here, not in a worker, if the parameters are invalid
  std::vector<TrackResult> results(n);
  std::atomic<int> next{0};
  auto worker = [&]() {
    PathFollowEnv env(VehicleParams{}, EnvParams{}, PathGenParams{});
    std::unique_ptr<Controller> c = Make(ctrl, a);
    for (int i = next++; i < n; i = next++) {
      env.Reset(first + static_cast<std::uint64_t>(i));
      results[i] = RunEpisode(env, *c, true);
      results[i].metrics.seed = first + static_cast<std::uint64_t>(i);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  Summary s;
  std::vector<double> times;
  for (const TrackResult& r : results) {
    s.tracks.push_back(r.metrics);
    double m = 0.0;
    for (std::size_t k = 0; k + 1 < r.log.size(); ++k) m = std::max(m, r.log[k].cte);
    s.max_cte_before_last.push_back(m);
    s.objective += TrackObjective(r.metrics) / n;
    if (r.metrics.completion_pct < 100.0) ++s.failures;
    times.insert(times.end(), r.act_seconds.begin(), r.act_seconds.end());
    s.act_max = std::max(s.act_max, r.act_seconds_max);
  }
  if (!times.empty()) {
    std::nth_element(times.begin(), times.begin() + static_cast<long>(times.size() / 2), times.end());
    s.act_median = times[times.size() / 2];
  }
  s.avg = AverageMetrics(results);
  return s;
}

double VAvgOf(std::uint64_t seed) {
  const Path p = GeneratePath(seed, PathGenParams{}, VehicleParams{});
  double sum = 0;
  for (double v : p.v_ref) sum += v;
  return sum / static_cast<double>(p.size());
}

// max_cte_bl: the largest cte before the final step (the final step of a
// completed track ends beyond the last waypoint, where the env's cte is the
// distance to that waypoint, up to v * dt).
void PrintTable(const std::vector<TrackMetrics>& tracks, const TrackMetrics& avg,
                const std::vector<double>& max_bl) {
  std::printf("%16s %7s %8s %8s %9s %9s %8s %10s %s\n", "seed", "v_mean", "avg_cte", "max_cte", "avg|dv|",
              "max|dv|", "compl%", "max_cte_bl", "end");
  double mean_bl = 0.0;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const TrackMetrics& m = tracks[i];
    mean_bl += max_bl[i] / static_cast<double>(tracks.size());
    std::printf("%16llu %7.2f %8.4f %8.4f %9.4f %9.4f %8.2f %10.4f %s\n",
                static_cast<unsigned long long>(m.seed), VAvgOf(m.seed), m.avg_cte, m.max_cte,
                m.avg_abs_dv, m.max_abs_dv, m.completion_pct, max_bl[i], EndReasonName(m.end_reason));
  }
  std::printf("%16s %7s %8.4f %8.4f %9.4f %9.4f %8.2f %10.4f\n", "average", "", avg.avg_cte, avg.max_cte,
              avg.avg_abs_dv, avg.max_abs_dv, avg.completion_pct, mean_bl);
}

std::string Describe(const std::string& ctrl, AllParams& a) {
  std::ostringstream o;
  for (auto& [k, f] : Keys(ctrl)) o << k << "=" << *f(a) << " ";
  if (ctrl == "mpc")
    o << "horizon=" << a.mpc.horizon << " max_iterations=" << a.mpc.max_iterations
      << " cold_iterations=" << a.mpc.cold_iterations;
  return o.str();
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s eval|tune|test CTRL [options] [key=value ...]\n", argv[0]);
    return 2;
  }
  const std::string cmd = argv[1], ctrl = argv[2];
  auto keys = Keys(ctrl);
  AllParams a;
  std::uint64_t first = 0;
  int n = 50, threads = 1, rounds = 3;
  std::vector<std::string> free_keys;
  for (int i = 3; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seeds" && i + 2 < argc) {
      first = std::strtoull(argv[i + 1], nullptr, 10);
      n = std::atoi(argv[i + 2]);
      i += 2;
    } else if (arg == "--threads" && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (arg == "--rounds" && i + 1 < argc) {
      rounds = std::atoi(argv[++i]);
    } else if (arg == "--free" && i + 1 < argc) {
      std::stringstream ss(argv[++i]);
      for (std::string k; std::getline(ss, k, ',');) free_keys.push_back(k);
    } else if (arg.find('=') != std::string::npos) {
      const std::string k = arg.substr(0, arg.find('='));
      const std::string text = arg.substr(arg.find('=') + 1);
      if (keys.count(k)) *keys[k](a) = std::atof(text.c_str());
      else if (!SetIntKey(a, ctrl, k, text)) throw Error("unknown key " + k);
    } else {
      throw Error("unknown argument " + arg);
    }
  }
  std::printf("%s %s\n", ctrl.c_str(), Describe(ctrl, a).c_str());

  if (cmd == "eval") {
    const Summary s = Run(ctrl, a, first, n, threads);
    PrintTable(s.tracks, s.avg, s.max_cte_before_last);
    std::printf("objective %.5f  failures %d/%d  act median %.3f ms  max %.3f ms\n", s.objective,
                s.failures, n, 1e3 * s.act_median, 1e3 * s.act_max);
  } else if (cmd == "log") {
    // Per-step log of one training track (first seed), for diagnosis.
    PathFollowEnv env(VehicleParams{}, EnvParams{}, PathGenParams{});
    std::unique_ptr<Controller> c = Make(ctrl, a);
    env.Reset(first);
    const TrackResult r = RunEpisode(env, *c, true);
    std::printf("step t x y theta v delta a0 a1 cte v_ref s act_ms\n");
    for (std::size_t i = 0; i < r.log.size(); ++i) {
      const StepRecord& l = r.log[i];
      std::printf("%zu %.1f %.3f %.3f %.4f %.3f %.4f %.4f %.4f %.4f %.3f %.2f %.3f\n", i, l.t, l.x, l.y,
                  l.theta, l.v, l.delta, l.a0, l.a1, l.cte, l.v_ref, l.s, 1e3 * r.act_seconds[i]);
    }
  } else if (cmd == "test") {
    PathFollowEnv env(VehicleParams{}, EnvParams{}, PathGenParams{});
    std::unique_ptr<Controller> c = Make(ctrl, a);
    const EvalResult r = EvaluateOnSeeds(*c, env, EvalParams{}, true);
    std::vector<TrackMetrics> tracks;
    std::vector<double> max_bl;
    for (const TrackResult& t : r.tracks) {
      tracks.push_back(t.metrics);
      double m = 0.0;
      for (std::size_t k = 0; k + 1 < t.log.size(); ++k) m = std::max(m, t.log[k].cte);
      max_bl.push_back(m);
    }
    PrintTable(tracks, r.average, max_bl);
    std::printf("act mean %.3f ms  median %.3f ms  max %.3f ms\n", 1e3 * r.act_seconds_mean,
                1e3 * r.act_seconds_median, 1e3 * r.act_seconds_max);
  } else if (cmd == "tune") {
    if (free_keys.empty()) throw Error("tune needs --free k1,k2,...");
    for (const std::string& k : free_keys)
      if (!keys.count(k)) throw Error("unknown free key " + k);
    Summary best = Run(ctrl, a, first, n, threads);
    std::printf("start objective %.5f failures %d cte %.4f dv %.4f\n", best.objective, best.failures,
                best.avg.avg_cte, best.avg.avg_abs_dv);
    const double factors[] = {2.0, 1.4, 1.15};
    for (int round = 0; round < rounds; ++round) {
      const double f = factors[std::min(round, 2)];
      for (const std::string& k : free_keys) {
        for (bool improved = true; improved;) {
          improved = false;
          for (double mult : {f, 1.0 / f}) {
            AllParams trial = a;
            double* p = keys[k](trial);
            const double old = *p;
            *p = old == 0.0 ? (mult > 1.0 ? 0.05 : 0.0) : old * mult;
            if (*p == old) continue;
            Summary s;
            try {
              s = Run(ctrl, trial, first, n, threads);
            } catch (const Error& e) {  // out of the valid range
              continue;
            }
            std::printf("  %s=%g objective %.5f failures %d cte %.4f dv %.4f\n", k.c_str(), *p,
                        s.objective, s.failures, s.avg.avg_cte, s.avg.avg_abs_dv);
            if (s.objective < best.objective - 1e-6) {
              best = s;
              a = trial;
              improved = true;
              break;
            }
          }
        }
      }
      std::printf("round %d: objective %.5f  %s\n", round, best.objective, Describe(ctrl, a).c_str());
      std::fflush(stdout);
    }
    std::printf("best objective %.5f failures %d cte %.4f max_cte %.4f dv %.4f\n  %s\n", best.objective,
                best.failures, best.avg.avg_cte, best.avg.max_cte, best.avg.avg_abs_dv,
                Describe(ctrl, a).c_str());
  } else {
    throw Error("unknown command " + cmd);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
