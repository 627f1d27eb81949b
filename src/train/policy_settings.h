// What a policy file records about the run that trained its actor: the
// observation scaling, the vehicle, the action history, the look-ahead past
// the path's end and a residual policy's base, all from the run's config.
// The trainer writes its policy files with these, and so does Python's
// pathfollow.save_policy for an actor trained outside it (docs/python.md).
#pragma once

#include "agent/obs_scaling.h"
#include "agent/policy.h"
#include "config/config.h"
#include "nn/networks.h"

namespace pf {

// The fixed observation scaling of a config: train.obs_scale_position,
// train.obs_scale_speed, train.obs_scale_v, and 1 / the maximum steering angle.
ObsScaling ObsScalingOf(const Config& cfg);

// The settings of a policy file for an actor of `actor`'s shape trained with
// `cfg`; a residual policy's base is told the nominal actuator of [policy].
PolicySettings PolicySettingsOf(const Config& cfg, const nn::ActorSettings& actor);

}  // namespace pf
