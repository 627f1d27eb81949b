// The settings of the runtime monitor (control/shield.h), the [shield]
// section of the config; in a header of their own so that the config does
// not depend on the monitor's code. docs/safety.md.
#pragma once

#include <string>

#include "common/range_check.h"

namespace pf {

struct ShieldParams {
  std::string fallback = "mpc";       // a registered controller (config/controller_factory.cc)
  double horizon = 1.0;               // [s] prediction horizon (0: no prediction)
  double hold_time = 0.1;             // [s] the proposal is held this long (at least a step), <= horizon
  std::string predict_with = "stanley";  // classical controller driving the rest of the prediction
  double cte_envelope = 1.0;          // [m] predicted |cte| above this hands over
  double heading_envelope_deg = 45.0; // [deg] predicted |heading error| above this hands over
  bool out_of_distribution = true;    // check observations against the policy's training statistics
  double ood_margin = 0.25;           // features may exceed their training range by this share of it
  double ood_distance = 1.5;          // distance score limit, x the largest training score
  // The fallback computes its action every step, also while the primary
  // drives, so that it takes over with a current plan (an MPC restarted
  // cold at speed in a curve can start badly); false: it is reset and
  // starts cold at each hand-over, and costs nothing while the primary drives.
  bool hot_standby = true;
  int release_steps = 10;             // clean steps before control returns to the primary
  double release_fraction = 0.5;      // envelopes for the release, as a share of the above
  // Each hand-over of an episode multiplies the clean steps the next release
  // needs by this (the k-th: release_steps x release_backoff^(k-1)), so a
  // primary that fails again and again soon stops getting control back; 1:
  // always release_steps.
  double release_backoff = 10.0;

  // Each field's range ("shield.<key>"; in control/shield.cc, beside the
  // controller registry the controllers are checked against).
  static const RangeTable<ShieldParams>& Ranges();
  // The rules between fields, their ranges aside: hold_time <= horizon.
  std::string CheckRules() const;
  // Empty if valid (the ranges, then the rules), else
  // "shield.<key> = <value>: <why>".
  std::string Validate() const;
};

}  // namespace pf
