// Observation statistics (control/obs_stats.h) of a policy that was saved
// without them: the observations of its own drives on tracks of its
// training distribution (the config's generator and world), for the
// runtime monitor's out-of-distribution check (docs/safety.md).
#pragma once

#include <cstdint>

#include "control/obs_stats.h"
#include "config/config.h"
#include "control/controller.h"

namespace pf {

// Drives `episodes` tracks (seeds first_seed, first_seed + 1, ...; training
// seeds, below the test seeds) under cfg and summarises every observation
// the driver was given. Throws pf::Error if episodes is not in [1, 100000]
// or a seed reaches the test seeds.
ObsStats ObsStatsFromRollouts(const Config& cfg, Controller& driver, int episodes, std::uint64_t first_seed);

}  // namespace pf
