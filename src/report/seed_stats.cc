#include "report/seed_stats.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/rng.h"

namespace pf {

double Mean(const std::vector<double>& v) {
  if (v.empty()) throw Error("statistics: no values");
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

double SampleSd(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) throw Error("statistics: no values");
  if (!(q >= 0 && q <= 1)) throw Error("statistics: quantile outside [0, 1]");
  std::sort(v.begin(), v.end());
  const double h = double(v.size() - 1) * q;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - double(lo)) * (v[hi] - v[lo]);
}

double InterquartileMean(std::vector<double> v) {
  if (v.empty()) throw Error("statistics: no values");
  std::sort(v.begin(), v.end());
  const std::size_t cut = v.size() / 4;
  return Mean(std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(cut),
                                  v.end() - static_cast<std::ptrdiff_t>(cut)));
}

Interval BootstrapCi(const std::vector<double>& v, const Statistic& statistic, const BootstrapParams& p) {
  if (v.empty()) throw Error("bootstrap: no values");
  if (p.resamples < 1) throw Error("bootstrap: resamples must be at least 1");
  if (!(p.level > 0 && p.level < 1)) throw Error("bootstrap: level must be in (0, 1)");
  Rng rng(p.seed);
  std::vector<double> stats(static_cast<std::size_t>(p.resamples));
  std::vector<double> sample(v.size());
  for (double& s : stats) {
    for (double& x : sample) x = v[rng.Below(v.size())];
    s = statistic(sample);
  }
  return {Quantile(stats, (1 - p.level) / 2), Quantile(stats, (1 + p.level) / 2)};
}

SeedStats ComputeSeedStats(const std::vector<double>& v, const BootstrapParams& p) {
  SeedStats s;
  s.n = static_cast<int>(v.size());
  s.mean = Mean(v);
  s.sd = SampleSd(v);
  s.iqm = InterquartileMean(v);
  s.mean_ci = BootstrapCi(v, Mean, p);
  s.iqm_ci = BootstrapCi(v, InterquartileMean, p);
  return s;
}

}  // namespace pf
