// Statistics across the seeds of one setting (docs/sweeps.md, "Statistics"):
// mean, sample standard deviation, the interquartile mean and percentile
// bootstrap confidence intervals, as recommended for few-seed deep-RL
// results by Agarwal et al. 2021, "Deep Reinforcement Learning at the Edge
// of the Statistical Precipice".
//
// Definitions (all deterministic; the bootstrap draws from pf::Rng with a
// fixed seed, so the same values give the same interval):
//   Quantile(v, q)     linear interpolation between order statistics:
//                      h = (n - 1) q, x[floor h] + (h - floor h)(x[floor h + 1] - x[floor h])
//                      (Hyndman & Fan type 7, numpy's default)
//   InterquartileMean  the mean of the values left after dropping the
//                      floor(n / 4) smallest and the floor(n / 4) largest
//                      (scipy.stats.trim_mean(v, 0.25), as rliable uses);
//                      for n < 4 nothing is dropped, it is the mean
//   BootstrapCi        B resamples of n values drawn with replacement
//                      (index = rng.Below(n)), the statistic of each, and the
//                      Quantile((1 - level) / 2) and Quantile((1 + level) / 2)
//                      of those B statistics
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace pf {

double Mean(const std::vector<double>& v);
double SampleSd(const std::vector<double>& v);  // 0 for fewer than two values
double Quantile(std::vector<double> v, double q);
double InterquartileMean(std::vector<double> v);

struct Interval {
  double lo = 0, hi = 0;
};

struct BootstrapParams {
  int resamples = 10000;                // B
  double level = 0.95;                  // coverage of the interval
  std::uint64_t seed = 20210721;        // pf::Rng seed; fixed, so summaries are reproducible
};

using Statistic = std::function<double(const std::vector<double>&)>;

// Throws pf::Error for no values or bad parameters.
Interval BootstrapCi(const std::vector<double>& v, const Statistic& statistic, const BootstrapParams& p = {});

// Everything a summary reports for one metric over the seeds.
struct SeedStats {
  int n = 0;
  double mean = 0, sd = 0, iqm = 0;
  Interval mean_ci, iqm_ci;
};
SeedStats ComputeSeedStats(const std::vector<double>& v, const BootstrapParams& p = {});

}  // namespace pf
