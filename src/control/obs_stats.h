// What a policy saw in training: statistics of the 77 observation numbers
// (control/observation.h layout, raw SI units) over the observations its training ended
// with, saved in the policy file and used by the runtime monitor
// (control/shield.h) to tell an observation unlike anything the policy
// learned from. docs/safety.md.
//
// Per feature i: min, max, mean and standard deviation. The distance score
// of an observation x is the root mean square of its z-scores,
//     d(x) = sqrt( (1/77) sum_i ((x_i - mean_i) / std_i)^2 ),
// (std_i floored at kMinStd so a constant feature cannot divide by zero),
// and the statistics keep the distribution of the training observations'
// own scores (99th and 99.9th percentile, maximum), so a threshold can be
// stated relative to what training looked like.
//
// In the policy file they are the metadata key "obs_stats" (JSON):
//   {"source": "...", "count": N, "min": [77], "max": [77], "mean": [77],
//    "std": [77], "distance": {"p99": d, "p999": d, "max": d}}
// Optional: a policy file without it loads as before. When present it is
// read strictly: exactly these keys, 77 finite numbers per array,
// min <= mean <= max, std >= 0, 0 <= p99 <= p999 <= max.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <string>

#include "control/observation.h"

namespace pf {

struct ObsStats {
  std::string source;  // how they were obtained, e.g. "replay buffer: 100000 transitions"
  long count = 0;      // observations summarised (>= 1)
  Observation min{}, max{}, mean{}, stddev{};
  double distance_p99 = 0.0, distance_p999 = 0.0, distance_max = 0.0;
};

// Below this a feature's standard deviation counts as this (raw units).
constexpr double kMinStd = 1e-6;

// Statistics of `count` observations; get(i, &obs) writes observation i
// (0 <= i < count). Called three times per observation (mean, spread,
// distances). Throws pf::Error if count < 1 or an observation is not finite.
ObsStats ComputeObsStats(std::size_t count, const std::function<void(std::size_t, Observation*)>& get,
                         const std::string& source);

// d(x) above.
double ObsDistance(const ObsStats& stats, const Observation& obs);

// The first feature outside [min - margin * (max - min), max + margin * (max - min)],
// or -1 if every feature is inside.
int FirstFeatureOutside(const ObsStats& stats, const Observation& obs, double margin);

// What feature i is, for messages: "waypoint 3 forward [m]", "v [m/s]", ...
std::string ObsFeatureName(int i);

// The "obs_stats" metadata value, and its strict reading (pf::Error naming
// `where` and the key).
std::string ObsStatsToJson(const ObsStats& stats);
ObsStats ParseObsStats(const std::string& json, const std::string& where);

}  // namespace pf
