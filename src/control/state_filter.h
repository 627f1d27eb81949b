// An extended Kalman filter of the MPC's state (mpc.estimator = "kalman"),
// on the MPC's own prediction model (control/mpc_model.h), with the
// wheelbase and a steering misalignment as two more states to estimate.
//
// A production stack does not plan from the raw localisation: its
// localisation filter fuses the sensors with a motion model driven by the
// commands, and reports a state whose noise is far below the sensors'. This
// filter does that with the model the MPC plans on, told the sensors'
// nominal noise (mpc.kalman_pose_sigma, kalman_heading_sigma,
// kalman_speed_sigma) and how far the car may stray from the model in one
// step (mpc.kalman_*_drift, the process noise).
//
// State z = (x of the model, L, b): the model's state, the wheelbase L and
// the road wheels' angle minus the steering angle b, each of the last two a
// random walk from the nominal value (the nominal wheelbase, no
// misalignment) with a prior sigma (kalman_wheelbase_sigma,
// kalman_steer_bias_sigma; 0: not estimated) and a drift per step
// (kalman_*_drift). A longer wheelbase turns the car less than the model
// predicts for every steering angle, a misaligned wheel turns it on a
// straight: offsets no feedback without integral action removes. Estimated,
// the MPC plans with them (offset-free MPC, the parameters as the
// disturbance model).
//
// Each step:
//   Predict: z <- (Apply(x, command applied during the step; L, b), L, b),
//            P <- F P F^T + Q, F = dz'/dz by central differences of Apply
//            (the model's own step, the actuator's clamps included);
//   Correct: the measured pose and speed m = (x, y, theta, v) with
//            R = diag(pose^2, pose^2, heading^2, speed^2): K = P H^T S^-1,
//            z <- z + K (m - Hz) (the heading innovation wrapped), P in
//            Joseph form; the steering angle, measured without noise, is
//            taken as measured.
// What no sensor measures (the commanded angle, the lagged acceleration,
// the lateral velocity and yaw rate) is estimated too, through the
// correlations the model carries.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>

#include "common/range_check.h"
#include "control/mpc_model.h"
#include "track/local_projection.h"

namespace pf {

struct KalmanParams {
  // The sensors' nominal noise (what a localisation module reports as its
  // covariance): sigma of x and y [m], of the heading [rad], of the speed [m/s].
  double pose_sigma = 0.1;
  double heading_sigma = 0.01;
  double speed_sigma = 0.05;
  // Process noise: sigma per step of the car's departure from the model.
  // Chosen on validation tracks 2e12+100 ... under "realistic"
  // (docs/controllers.md); smaller values change little, 10x larger lose accuracy.
  double pose_drift = 0.003;      // [m]
  double heading_drift = 0.0003;  // [rad]
  double speed_drift = 0.02;      // [m/s]
  // The wheelbase as a state: its prior sigma [m] (0: the nominal one, not
  // estimated) and the sigma per step of its random walk [m].
  double wheelbase_sigma = 0.3;
  double wheelbase_drift = 1e-4;
  // The steering misalignment as a state [rad], likewise (0: none, not
  // estimated; chosen on the same validation tracks, where 0.005 and 0.05
  // each lose a track that starts into a curve at the edge of what the
  // actuator allows, and a 2 deg misalignment is found at 0.01).
  double steer_bias_sigma = 0.01;
  double steer_bias_drift = 1e-6;

  // Each field's range, by key ("kalman_pose_sigma") after the section of
  // the controller that holds it.
  static const RangeTable<KalmanParams>& Ranges();
  // "" if every field is in its range, else "<section>.<key> = <value>: <why>".
  std::string Validate(const std::string& section) const;
};

// Clamps an estimated wheelbase to [0.5, 2] x `nominal_wheelbase` and a
// misalignment to +-0.1 rad (about 5.7 deg). Out of line (mpc.cc): the
// filter's code is compiled into the same functions as the solver's, and
// the solver's bits must not depend on it.
void KeepFilterParametersPlausible(double nominal_wheelbase, double* wheelbase, double* steer_bias);

template <class Model>
class StateFilter {
 public:
  static constexpr int N = Model::kStates;
  static constexpr int M = N + 2;  // the model's state, the wheelbase, the misalignment
  static constexpr int kL = N, kB = N + 1;
  using State = typename Model::State;
  using Vec = Eigen::Matrix<double, M, 1>;
  using Mat = Eigen::Matrix<double, M, M>;

  explicit StateFilter(const KalmanParams& k) : k_(k) {
    q_.setZero();
    q_[0] = q_[1] = k.pose_drift * k.pose_drift;
    q_[2] = k.heading_drift * k.heading_drift;
    q_[3] = k.speed_drift * k.speed_drift;
    q_[kL] = k.wheelbase_drift * k.wheelbase_drift;
    q_[kB] = k.steer_bias_drift * k.steer_bias_drift;
    r_.setZero();
    r_(0, 0) = r_(1, 1) = k.pose_sigma * k.pose_sigma;
    r_(2, 2) = k.heading_sigma * k.heading_sigma;
    r_(3, 3) = k.speed_sigma * k.speed_sigma;
  }

  // At an episode's start: the model's initial state, the nominal
  // wheelbase, no misalignment; the pose and speed as uncertain as one
  // measurement.
  void Reset(const State& x0, double wheelbase) {
    nominal_wheelbase_ = wheelbase;
    z_.template head<N>() = x0;
    z_[kL] = wheelbase;
    z_[kB] = 0.0;
    p_.setZero();
    for (int i = 0; i < 4; ++i) p_(i, i) = r_(i, i);
    p_(kL, kL) = k_.wheelbase_sigma * k_.wheelbase_sigma;
    p_(kB, kB) = k_.steer_bias_sigma * k_.steer_bias_sigma;
  }

  // The time update through the command that acted during the step; `model`
  // is left planning with the estimated wheelbase and misalignment.
  void Predict(Model* model, const Action& applied) {
    const Vec z0 = z_;
    for (int i = 0; i < M; ++i) {
      const double h = 1e-6 * std::max(1.0, std::abs(z0[i]));
      Vec zp = z0, zm = z0;
      zp[i] += h;
      zm[i] -= h;
      f_.col(i) = (Step(model, zp, applied) - Step(model, zm, applied)) / (2.0 * h);
    }
    z_ = Step(model, z0, applied);
    p_ = f_ * p_ * f_.transpose();
    p_.diagonal() += q_;
    KeepParametersPlausible();
    model->SetWheelbase(z_[kL]);
    model->SetSteerBias(z_[kB]);
  }

  // The measurement update with the estimate's pose and speed; returns the
  // filtered state to plan from.
  State Correct(const VehicleState& est) {
    Eigen::Matrix<double, 4, 1> innovation(est.x - z_[0], est.y - z_[1], WrapAngle(est.theta - z_[2]),
                                           est.v - z_[3]);
    const Eigen::Matrix<double, 4, 4> s = p_.template topLeftCorner<4, 4>() + r_;
    const Eigen::Matrix<double, M, 4> pht = p_.template leftCols<4>();
    gain_ = s.ldlt().solve(pht.transpose()).transpose();
    z_ += gain_ * innovation;
    ikh_.setIdentity();
    ikh_.template leftCols<4>() -= gain_;
    p_ = ikh_ * p_ * ikh_.transpose() + gain_ * r_ * gain_.transpose();
    z_[4] = est.delta;  // measured without noise
    KeepParametersPlausible();
    return z_.template head<N>();
  }

  double wheelbase() const { return z_[kL]; }
  double steer_bias() const { return z_[kB]; }

 private:
  // Whatever the innovations, the MPC never plans on a wheelbase outside
  // half to twice the nominal one or a misalignment beyond 0.1 rad
  // (a car that slips, which the kinematic model explains as geometry,
  // must not drive the estimate to a wheelbase of zero).
  void KeepParametersPlausible() { KeepFilterParametersPlausible(nominal_wheelbase_, &z_[kL], &z_[kB]); }

  Vec Step(Model* model, const Vec& z, const Action& applied) const {
    model->SetWheelbase(z[kL]);
    model->SetSteerBias(z[kB]);
    Vec n;
    n.template head<N>() = model->Apply(z.template head<N>(), applied);
    n[kL] = z[kL];
    n[kB] = z[kB];
    return n;
  }

  KalmanParams k_;
  double nominal_wheelbase_ = 1.0;
  Vec z_ = Vec::Zero();
  Mat p_ = Mat::Zero();
  Mat f_ = Mat::Zero();
  Mat ikh_ = Mat::Zero();
  Vec q_;
  Eigen::Matrix<double, 4, 4> r_;
  Eigen::Matrix<double, M, 4> gain_ = Eigen::Matrix<double, M, 4>::Zero();
};

}  // namespace pf
