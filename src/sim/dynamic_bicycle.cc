#include "sim/dynamic_bicycle.h"

#include <algorithm>
#include <cmath>

namespace pf {

namespace {

// Longest integration sub-step of the dynamic model [s]. The linearly
// implicit update is stable for any step; this bound keeps it accurate for
// the yaw mode (about 1-2 Hz for a passenger car) up to highway speed.
constexpr double kMaxSubStep = 0.02;

std::string BlendSpeedRule(const DynamicVehicleParams& p) {
  if (p.blend_speed_high > p.blend_speed_low) return {};
  return ValueError("vehicle.blend_speed_high", p.blend_speed_high, "must be > vehicle.blend_speed_low");
}

// Weight of the dynamic model at speed v: 0 below blend_speed_low, 1 above
// blend_speed_high, linear in between.
double DynamicWeight(const DynamicVehicleParams& p, double v) {
  if (v <= p.blend_speed_low) return 0.0;
  if (v >= p.blend_speed_high) return 1.0;
  return (v - p.blend_speed_low) / (p.blend_speed_high - p.blend_speed_low);
}

// Everything a step needs that does not change during it.
struct StepModel {
  double lf, lr;                // [m] CG to front and rear axle
  double wheelbase;             // [m]
  double cf, cr;                // [N/rad] axle cornering stiffness
  double inv_mass, inv_inertia;
  double fy_max_front;          // [N] lateral friction limit of each axle
  double fy_max_rear;
  double ay_max;                // [m/s^2] lateral acceleration limit, mu_lat * g
  double sin_steer, cos_steer, tan_steer;
  double accel;                 // [m/s^2] longitudinal acceleration after the friction limit
  double min_slip_speed;        // [m/s] speed floor of the slip-angle denominators
};

// The longitudinal force takes its share of the friction circle first; the
// lateral force gets the rest, sqrt((mu g)^2 - a^2) per unit mass on each
// axle (the longitudinal force is shared in proportion to the axle loads).
StepModel MakeStepModel(const DynamicVehicleParams& p, double wheelbase, double mu, double steer,
                        double accel) {
  StepModel m;
  m.wheelbase = wheelbase;
  m.lf = p.cg_to_front;
  m.lr = wheelbase - p.cg_to_front;
  m.cf = p.cornering_stiffness_front;
  m.cr = p.cornering_stiffness_rear;
  m.inv_mass = 1.0 / p.mass;
  m.inv_inertia = 1.0 / p.yaw_inertia;
  const double a_max = std::max(mu, 0.0) * kGravity;
  m.accel = std::clamp(accel, -a_max, a_max);
  m.ay_max = std::sqrt(std::max(0.0, a_max * a_max - m.accel * m.accel));
  // Static axle loads m g lr / L and m g lf / L, times the lateral share of mu.
  m.fy_max_front = p.mass * m.ay_max * m.lr / wheelbase;
  m.fy_max_rear = p.mass * m.ay_max * m.lf / wheelbase;
  m.sin_steer = std::sin(steer);
  m.cos_steer = std::cos(steer);
  m.tan_steer = std::tan(steer);
  m.min_slip_speed = p.blend_speed_low;
  return m;
}

// Kinematic yaw rate v tan(steer) / L, limited to |v r| <= ay_max.
double KinematicYawRate(const StepModel& m, double v) {
  const double r = v * m.tan_steer / m.wheelbase;
  if (std::abs(v * r) > m.ay_max) return std::copysign(m.ay_max / std::abs(v), r);
  return r;
}

DynamicState KinematicState(const StepModel& m, double v) {
  DynamicState d;
  d.yaw_rate = KinematicYawRate(m, v);
  d.v_lat = m.lr * d.yaw_rate;
  return d;
}

// The explicit Euler step of StepVehicle (pose from the state before the
// step), with the friction-limited yaw rate and the speed clamped at 0.
void KinematicStep(const StepModel& m, double dt, VehicleState* s) {
  const double v = s->v;
  const double yaw_rate = KinematicYawRate(m, v);
  s->x += v * std::cos(s->theta) * dt;
  s->y += v * std::sin(s->theta) * dt;
  s->theta += yaw_rate * dt;
  s->v = std::max(0.0, v + m.accel * dt);
}

// Axle lateral forces and their derivatives with respect to the lateral
// velocity (d/dv_lat) and, for the rear, the yaw rate (the front's d/dr is
// lf times its d/dv_lat).
struct AxleForces {
  double front = 0.0, rear = 0.0;        // [N] in the wheel frame (front) and body frame (rear)
  double dfront_dvlat = 0.0;             // [N s/m]
  double drear_dvlat = 0.0;              // [N s/m]; d rear / d yaw_rate = -lr * this
};

AxleForces ComputeAxleForces(const StepModel& m, double v_lat, double yaw_rate, double v) {
  const double vx = std::max(v, m.min_slip_speed);
  AxleForces f;
  // Front slip angle alpha = steer - beta_f, beta_f = atan((v_lat + lf r) / vx);
  // tan(alpha) from the sum formula avoids an atan, and a non-positive
  // cosine means the wheel slides sideways or backwards (fully saturated).
  const double tan_beta = (v_lat + m.lf * yaw_rate) / vx;
  const double num = m.sin_steer - m.cos_steer * tan_beta;
  const double den = m.cos_steer + m.sin_steer * tan_beta;
  double slope = 0.0;
  if (den > 0.0) {
    const double tan_alpha = num / den;
    f.front = BrushTireForce(m.cf, m.fy_max_front, tan_alpha, &slope);
    // d tan(alpha) / d v_lat = -(1 + tan^2 alpha) / (1 + tan^2 beta) / vx.
    f.dfront_dvlat = -slope * (1.0 + tan_alpha * tan_alpha) / ((1.0 + tan_beta * tan_beta) * vx);
  } else {
    f.front = std::copysign(m.fy_max_front, num);
  }
  // Rear: tan(alpha_r) = -(v_lat - lr r) / vx.
  f.rear = BrushTireForce(m.cr, m.fy_max_rear, -(v_lat - m.lr * yaw_rate) / vx, &slope);
  f.drear_dvlat = -slope / vx;
  return f;
}

// Heading as its cosine and sine, rotated incrementally: the sub-steps turn
// by small angles, for which a short series is exact to rounding and much
// cheaper than a cos and a sin per sub-step.
struct Heading {
  double c, s;
  void Rotate(double angle) {
    double ca, sa;
    if (std::abs(angle) < 0.05) {  // series error below angle^6/720 < 2e-11
      const double a2 = angle * angle;
      ca = 1.0 - a2 * (0.5 - a2 / 24.0);
      sa = angle * (1.0 - a2 * (1.0 / 6.0 - a2 / 120.0));
    } else {
      ca = std::cos(angle);
      sa = std::sin(angle);
    }
    const double c_new = c * ca - s * sa;
    s = s * ca + c * sa;
    c = c_new;
  }
};

// One sub-step of length h: the lateral velocity and yaw rate by a linearly
// implicit (Rosenbrock) step, which is stable for the stiff tire dynamics at
// low speed, then the pose with the new velocities.
void DynamicSubStep(const StepModel& m, double h, VehicleState* s, DynamicState* d, Heading* heading) {
  const double v = s->v;
  const AxleForces f = ComputeAxleForces(m, d->v_lat, d->yaw_rate, v);
  const double front_y = f.front * m.cos_steer;  // front force in the body frame
  const double f_vlat = (front_y + f.rear) * m.inv_mass - v * d->yaw_rate;
  const double f_yaw = (m.lf * front_y - m.lr * f.rear) * m.inv_inertia;
  const double kf = f.dfront_dvlat * m.cos_steer;
  const double kr = f.drear_dvlat;
  const double j11 = (kf + kr) * m.inv_mass;
  const double j12 = (m.lf * kf - m.lr * kr) * m.inv_mass - v;
  const double j21 = (m.lf * kf - m.lr * kr) * m.inv_inertia;
  const double j22 = (m.lf * m.lf * kf + m.lr * m.lr * kr) * m.inv_inertia;
  // Solve (I - h/2 J) delta = h f by Cramer's rule: the linearly implicit
  // trapezoidal rule, second-order accurate and stable for the stiff tire
  // dynamics. Falls back to explicit Euler if the matrix is near singular
  // (an unstable, oversteering car).
  const double g = 0.5 * h;
  const double a11 = 1.0 - g * j11, a12 = -g * j12, a21 = -g * j21, a22 = 1.0 - g * j22;
  const double det = a11 * a22 - a12 * a21;
  double dv_lat = h * f_vlat, dyaw = h * f_yaw;
  if (det > 0.1) {
    const double b1 = dv_lat, b2 = dyaw;
    dv_lat = (a22 * b1 - a12 * b2) / det;
    dyaw = (a11 * b2 - a21 * b1) / det;
  }
  d->v_lat += dv_lat;
  d->yaw_rate += dyaw;
  // Rear axle: body velocity (v, v_lat - lr r) rotated into the world.
  const double v_lat_rear = d->v_lat - m.lr * d->yaw_rate;
  s->x += (v * heading->c - v_lat_rear * heading->s) * h;
  s->y += (v * heading->s + v_lat_rear * heading->c) * h;
  s->theta += d->yaw_rate * h;
  heading->Rotate(d->yaw_rate * h);
  s->v = std::max(0.0, v + m.accel * h);
}

void DynamicStep(const StepModel& m, double dt, VehicleState* s, DynamicState* d) {
  const int n = std::max(1, static_cast<int>(std::ceil(dt / kMaxSubStep - 1e-9)));
  const double h = dt / n;
  Heading heading{std::cos(s->theta), std::sin(s->theta)};
  for (int i = 0; i < n; ++i) DynamicSubStep(m, h, s, d, &heading);
}

double Lerp(double a, double b, double w) { return a + w * (b - a); }

}  // namespace

const RangeTable<DynamicVehicleParams>& DynamicVehicleParams::Ranges() {
  using P = DynamicVehicleParams;
  static const RangeTable<P> table = {
      {"vehicle.mass", &P::mass, Range::Closed(100.0, 50000.0).Unit("kg")},
      {"vehicle.yaw_inertia", &P::yaw_inertia, Range::Closed(10.0, 1e6).Unit("kg m^2")},
      {"vehicle.cg_to_front", &P::cg_to_front, Range::Open(0.0, 20.0).Unit("m")},  // and < vehicle.wheelbase
      {"vehicle.cornering_stiffness_front", &P::cornering_stiffness_front, Range::Closed(1e3, 1e7).Unit("N/rad")},
      {"vehicle.cornering_stiffness_rear", &P::cornering_stiffness_rear, Range::Closed(1e3, 1e7).Unit("N/rad")},
      {"vehicle.blend_speed_low", &P::blend_speed_low, Range::Closed(0.1, 10.0).Unit("m/s")},
      {"vehicle.blend_speed_high", &P::blend_speed_high, Range::OpenLow(0.0, 30.0).Unit("m/s")},  // and > low
  };
  return table;
}

std::string DynamicVehicleParams::CheckRules(double wheelbase) const {
  if (std::string err = BlendSpeedRule(*this); !err.empty()) return err;
  if (!(cg_to_front < wheelbase))
    return ValueError("vehicle.cg_to_front", cg_to_front, "must be in (0, vehicle.wheelbase) m");
  return {};
}

std::string DynamicVehicleParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return BlendSpeedRule(*this);
}

std::string DynamicVehicleParams::Validate(double wheelbase) const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return CheckRules(wheelbase);
}

double BrushTireForce(double c, double max_force, double tan_slip, double* slope) {
  if (slope) *slope = 0.0;
  if (!(max_force > 0.0)) return 0.0;
  // Fiala: F = C z - C^2 |z| z / (3 Fmax) + C^3 z^3 / (27 Fmax^2) up to the
  // full-sliding slip z_slide = 3 Fmax / C, then Fmax. With u = |z| / z_slide
  // this is Fmax (1 - (1 - u)^3), slope C (1 - u)^2.
  const double u = std::abs(tan_slip) * c / (3.0 * max_force);
  if (u >= 1.0) return std::copysign(max_force, tan_slip);
  const double rest = 1.0 - u;
  if (slope) *slope = c * rest * rest;
  return std::copysign(max_force * (1.0 - rest * rest * rest), tan_slip);
}

DynamicState KinematicDynamicState(const DynamicVehicleParams& p, double wheelbase, double mu,
                                   double steer, double v) {
  return KinematicState(MakeStepModel(p, wheelbase, mu, steer, 0.0), v);
}

void StepDynamicBicycle(const DynamicVehicleParams& p, double wheelbase, double mu, double dt,
                        double steer, double accel, VehicleState* s, DynamicState* d) {
  const StepModel m = MakeStepModel(p, wheelbase, mu, steer, accel);
  const double w = DynamicWeight(p, s->v);
  if (w == 0.0) {
    KinematicStep(m, dt, s);
    *d = KinematicState(m, s->v);
    return;
  }
  VehicleState dyn = *s;
  DynamicStep(m, dt, &dyn, d);
  if (w == 1.0) {
    *s = dyn;
    return;
  }
  // Blend zone: the two models' one-step maps, weighted by the speed at the
  // start of the step, so the result is continuous in the speed.
  VehicleState kin = *s;
  KinematicStep(m, dt, &kin);
  const DynamicState dkin = KinematicState(m, kin.v);
  s->x = Lerp(kin.x, dyn.x, w);
  s->y = Lerp(kin.y, dyn.y, w);
  s->theta = Lerp(kin.theta, dyn.theta, w);
  s->v = Lerp(kin.v, dyn.v, w);
  d->v_lat = Lerp(dkin.v_lat, d->v_lat, w);
  d->yaw_rate = Lerp(dkin.yaw_rate, d->yaw_rate, w);
}

double LateralAcceleration(const DynamicVehicleParams& p, double wheelbase, double mu, double steer,
                           double accel, const VehicleState& s, const DynamicState& d) {
  const StepModel m = MakeStepModel(p, wheelbase, mu, steer, accel);
  const double w = DynamicWeight(p, s.v);
  const double kinematic = s.v * KinematicYawRate(m, s.v);
  if (w == 0.0) return kinematic;
  const AxleForces f = ComputeAxleForces(m, d.v_lat, d.yaw_rate, s.v);
  const double dynamic = (f.front * m.cos_steer + f.rear) * m.inv_mass;
  return Lerp(kinematic, dynamic, w);
}

}  // namespace pf
