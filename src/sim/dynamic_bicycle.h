// Dynamic single-track (bicycle) model with brush tires, blended into the
// kinematic model of vehicle.h at low speed.
//
// The pose uses the same reference point as the kinematic model (x, y = rear
// axle, theta = heading, v = longitudinal speed), so the two models are
// interchangeable behind the same actuator model: the caller limits the
// steering angle and the acceleration and owns VehicleState::delta. The
// dynamic model adds the lateral velocity of the centre of gravity (CG) and
// the yaw rate (DynamicState).
//
// Lateral tire forces: a brush (Fiala) tire per axle on the linear cornering
// stiffness, saturating at the friction limit of the axle. Axle loads are
// the static ones from the CG position; longitudinal load transfer is not
// modelled (it needs the CG height, which the single-track model otherwise
// does not use). The longitudinal force acts along the body axis and takes
// its share of the friction circle first (see StepDynamicBicycle).
//
// docs/vehicle_dynamics.md derives the equations.
#pragma once

#include <string>

#include "sim/vehicle.h"

namespace pf {

constexpr double kGravity = 9.81;  // [m/s^2]

struct DynamicState {  // what the dynamic model carries beyond the kinematic VehicleState
  double v_lat = 0.0;     // [m/s] lateral velocity of the CG in the body frame (> 0: to the left)
  double yaw_rate = 0.0;  // [rad/s] (> 0: turning left)
};

// The values the kinematic model implies at speed v and steering angle
// `steer` (no slip at the rear axle), with the yaw rate limited so that the
// lateral acceleration v * yaw_rate stays within the friction limit mu * g.
DynamicState KinematicDynamicState(const DynamicVehicleParams& p, double wheelbase, double mu,
                                   double steer, double v);

// One step of length dt. `s` uses the same reference point as the kinematic
// model; s->delta is not changed (the actuator model owns it). `steer` is the
// actual road-wheel angle [rad], `accel` the actual longitudinal acceleration
// [m/s^2] (both already limited by the caller; accel is further limited to
// the friction limit mu * g). mu is the road friction coefficient, in
// (0, 2]; wheelbase in metres; p must pass Validate(wheelbase).
//
// Below p.blend_speed_low the step is exactly the kinematic StepVehicle step
// (same explicit Euler update of x, y, theta from the state before the step)
// except that the speed is clamped at 0 and the yaw rate at the friction
// limit. The speed never goes negative: the model drives forwards only.
// Allocates nothing.
void StepDynamicBicycle(const DynamicVehicleParams& p, double wheelbase, double mu, double dt,
                        double steer, double accel, VehicleState* s, DynamicState* d);

// Lateral acceleration of the CG [m/s^2] at the state (s, d) under the
// inputs (steer, accel): the blend of the tire forces over the mass (dynamic
// model) and v * yaw_rate of the kinematic model, with the same blend weight
// as StepDynamicBicycle. Its magnitude never exceeds mu * g.
double LateralAcceleration(const DynamicVehicleParams& p, double wheelbase, double mu, double steer,
                           double accel, const VehicleState& s, const DynamicState& d);

// Lateral force [N] of a brush (Fiala) tire of cornering stiffness c [N/rad]
// and friction limit max_force [N] at slip angle tangent tan_slip; the slope
// dF/d(tan_slip) goes to *slope if slope is not null. Exposed for tests.
double BrushTireForce(double c, double max_force, double tan_slip, double* slope = nullptr);

}  // namespace pf
