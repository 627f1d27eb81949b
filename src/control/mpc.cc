#include "control/mpc.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/io.h"
#include "control/mpc_path.h"

namespace pf {

std::string MpcParams::Validate() const {
  auto bad = [](const char* key, double v, const char* why) {
    return std::string("mpc.") + key + " = " + FormatExact(v) + ": " + why;
  };
  auto badi = [](const char* key, int v, const char* why) {
    return std::string("mpc.") + key + " = " + std::to_string(v) + ": " + why;
  };
  if (!(horizon >= 1 && horizon <= 200)) return badi("horizon", horizon, "must be in [1, 200]");
  if (!(max_iterations >= 1 && max_iterations <= 1000))
    return badi("max_iterations", max_iterations, "must be in [1, 1000]");
  if (!(cold_iterations >= 1 && cold_iterations <= 10000))
    return badi("cold_iterations", cold_iterations, "must be in [1, 10000]");
  if (!(tolerance >= 0.0 && tolerance <= 1.0)) return bad("tolerance", tolerance, "must be in [0, 1]");
  const struct { const char* key; double v; } weights[] = {
      {"w_cte", w_cte}, {"w_speed", w_speed}, {"w_heading", w_heading},
      {"w_steer_rate", w_steer_rate}, {"w_accel", w_accel}, {"terminal_weight", terminal_weight}};
  for (const auto& w : weights)
    if (!(w.v >= 0.0 && w.v <= 1e6)) return bad(w.key, w.v, "must be in [0, 1e6]");
  if (!(w_cte > 0.0)) return bad("w_cte", w_cte, "must be > 0 (the cross-track error is what the MPC tracks)");
  if (!(delay_compensation >= 0.0 && delay_compensation <= 1.0))
    return bad("delay_compensation", delay_compensation, "must be in [0, 1] s");
  if (!(plan_past_end >= 0.0 && plan_past_end <= 20.0))
    return bad("plan_past_end", plan_past_end, "must be in [0, 20] s");
  return {};
}

namespace {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Vec2 = Eigen::Matrix<double, 2, 1>;
using Mat55 = Eigen::Matrix<double, 5, 5>;
using Mat52 = Eigen::Matrix<double, 5, 2>;
using Mat25 = Eigen::Matrix<double, 2, 5>;
using Mat22 = Eigen::Matrix<double, 2, 2>;

enum { X = 0, Y = 1, TH = 2, V = 3, D = 4 };

Vec5 ToVec(const VehicleState& s) { return Vec5(s.x, s.y, s.theta, s.v, s.delta); }
VehicleState ToState(const Vec5& x) { return VehicleState{x[X], x[Y], x[TH], x[V], x[D]}; }

struct Limits {
  double dt, L, max_steer, max_rate, max_accel;
};

// The slowest speed a plan brakes to (ControlBounds).
constexpr double kMinPlanSpeed = 0.5;  // [m/s]

// Bounds of the control at state x: the rate limit, the steering limit
// expressed as a bound on the rate, and the speed floor.
void ControlBounds(const Limits& lim, const Vec5& x, Vec2* lo, Vec2* hi) {
  (*lo)[0] = std::max(-lim.max_rate, (-lim.max_steer - x[D]) / lim.dt);
  (*hi)[0] = std::min(lim.max_rate, (lim.max_steer - x[D]) / lim.dt);
  if ((*lo)[0] > (*hi)[0]) (*lo)[0] = (*hi)[0] = 0.5 * ((*lo)[0] + (*hi)[0]);
  // The environment ends an episode when the car stops (v <= 0): the plan
  // never brakes below kMinPlanSpeed, so stopping (or reversing) is not a
  // way out of a large error. A car already slower (a path with v_ref
  // below it) may hold its speed, not brake.
  (*lo)[1] = std::max(-lim.max_accel, std::min(0.0, (kMinPlanSpeed - x[V]) / lim.dt));
  (*hi)[1] = lim.max_accel;
}

// The model of docs/environment.md with the rate and acceleration already within the limits.
Vec5 Dynamics(const Limits& lim, const Vec5& x, const Vec2& u) {
  Vec5 n;
  n[X] = x[X] + x[V] * std::cos(x[TH]) * lim.dt;
  n[Y] = x[Y] + x[V] * std::sin(x[TH]) * lim.dt;
  n[TH] = x[TH] + x[V] * std::tan(x[D]) / lim.L * lim.dt;
  n[V] = x[V] + u[1] * lim.dt;
  n[D] = std::clamp(x[D] + u[0] * lim.dt, -lim.max_steer, lim.max_steer);
  return n;
}

void Linearise(const Limits& lim, const Vec5& x, Mat55* A, Mat52* B) {
  const double c = std::cos(x[TH]), s = std::sin(x[TH]), t = std::tan(x[D]);
  A->setIdentity();
  (*A)(X, TH) = -x[V] * s * lim.dt;
  (*A)(X, V) = c * lim.dt;
  (*A)(Y, TH) = x[V] * c * lim.dt;
  (*A)(Y, V) = s * lim.dt;
  (*A)(TH, V) = t / lim.L * lim.dt;
  (*A)(TH, D) = x[V] * (1.0 + t * t) / lim.L * lim.dt;
  B->setZero();
  (*B)(D, 0) = lim.dt;
  (*B)(V, 1) = lim.dt;
}

struct Weights {
  double cte, speed, heading, rate, accel, terminal;
};

// A rollout: states, the controls actually applied, projections and cost.
struct Trajectory {
  std::vector<Vec5> x;             // N + 1
  std::vector<Vec2> u;             // N
  std::vector<LocalProjection> proj;  // N + 1 (proj[0] unused for the cost)
  double cost = 0.0;
};

double StateCost(const Weights& w, const Vec5& x, const LocalProjection& pr, double scale) {
  const double e = pr.lateral;
  const double eh = WrapAngle(x[TH] - pr.heading_smooth);
  const double ev = x[V] - pr.v_ref;
  return scale * (w.cte * e * e + w.speed * ev * ev + w.heading * eh * eh);
}

double ControlCost(const Weights& w, const Limits& lim, const Vec2& u) {
  const double r = u[0] / lim.max_rate, a = u[1] / lim.max_accel;
  return w.rate * r * r + w.accel * a * a;
}

// Projects every state of the trajectory, each searching forward from the
// previous one, and sums the cost.
void Evaluate(const Path& path, const Weights& w, const Limits& lim, std::size_t segment_hint,
              Trajectory* tr) {
  const std::size_t n = tr->u.size();
  tr->proj.resize(n + 1);
  std::size_t seg = segment_hint;
  double s_prev = path.s[std::min(segment_hint, path.size() - 1)];
  double cost = 0.0;
  for (std::size_t k = 0; k <= n; ++k) {
    const Vec5& x = tr->x[k];
    const std::size_t first = seg > 0 ? seg - 1 : 0;
    const double reach = std::abs(x[V]) * lim.dt * (k == 0 ? 0.0 : 1.5) + 3.0 +
                         (k == 0 ? 0.0 : std::abs(tr->proj[k - 1].lateral));
    const LocalProjection pr = ProjectLocal(path, x[X], x[Y], first, s_prev + reach);
    tr->proj[k] = pr;
    seg = pr.segment;
    s_prev = pr.s;
    if (k > 0) cost += StateCost(w, x, pr, k == n ? w.terminal : 1.0);
    if (k < n) cost += ControlCost(w, lim, tr->u[k]);
  }
  tr->cost = cost;
}

// Gauss-Newton gradient and Hessian of the state cost at step k.
void StateCostDerivatives(const Weights& w, const Vec5& x, const LocalProjection& pr, double scale,
                          Vec5* lx, Mat55* lxx) {
  lx->setZero();
  lxx->setZero();
  // Cross-track error: e = n . (p - p_proj), n the left normal.
  Vec5 je = Vec5::Zero();
  je[X] = -pr.ty;
  je[Y] = pr.tx;
  // Heading error.
  Vec5 jh = Vec5::Zero();
  jh[TH] = 1.0;
  // Speed error v - v_ref(s(p)), ds/dp = tangent.
  Vec5 jv = Vec5::Zero();
  jv[V] = 1.0;
  jv[X] = -pr.dvref_ds * pr.tx;
  jv[Y] = -pr.dvref_ds * pr.ty;
  const double e = pr.lateral;
  const double eh = WrapAngle(x[TH] - pr.heading_smooth);
  const double ev = x[V] - pr.v_ref;
  *lx = 2.0 * scale * (w.cte * e * je + w.heading * eh * jh + w.speed * ev * jv);
  *lxx = 2.0 * scale *
         (w.cte * je * je.transpose() + w.heading * jh * jh.transpose() + w.speed * jv * jv.transpose());
}

// min 0.5 d'Hd + g'd  s.t.  lo <= d <= hi, exactly, by trying every active
// set of the two dimensions (each free, at its lower or at its upper bound).
// Returns false if H is not positive definite. free[i] tells which
// dimensions are not at a bound in the solution.
bool BoxQp2(const Mat22& H, const Vec2& g, const Vec2& lo, const Vec2& hi, Vec2* d, bool free[2]) {
  const double det = H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0);
  if (!(H(0, 0) > 0.0 && H(1, 1) > 0.0 && det > 0.0)) return false;
  double best = std::numeric_limits<double>::infinity();
  constexpr double kEps = 1e-12;
  for (int m0 = 0; m0 < 3; ++m0) {    // 0 free, 1 lower, 2 upper
    for (int m1 = 0; m1 < 3; ++m1) {
      Vec2 c;
      if (m0 == 0 && m1 == 0) {
        c = -H.inverse() * g;
      } else if (m0 == 0) {
        c[1] = m1 == 1 ? lo[1] : hi[1];
        c[0] = -(g[0] + H(0, 1) * c[1]) / H(0, 0);
      } else if (m1 == 0) {
        c[0] = m0 == 1 ? lo[0] : hi[0];
        c[1] = -(g[1] + H(1, 0) * c[0]) / H(1, 1);
      } else {
        c[0] = m0 == 1 ? lo[0] : hi[0];
        c[1] = m1 == 1 ? lo[1] : hi[1];
      }
      if (c[0] < lo[0] - kEps || c[0] > hi[0] + kEps || c[1] < lo[1] - kEps || c[1] > hi[1] + kEps) continue;
      const double f = 0.5 * c.dot(H * c) + g.dot(c);
      if (f < best) {
        best = f;
        *d = c;
        free[0] = m0 == 0;
        free[1] = m1 == 0;
      }
    }
  }
  return true;
}

// A second initial guess: the plan of a pure-pursuit steering law (look-ahead
// 0.5 s * v + 0.5 m, the tuned defaults of pure_pursuit.h) with the speed
// controller's feed-forward, rolled out through the model. It keeps the
// first solve of an episode (which has no previous plan) and any step whose
// shifted plan has become poor out of the bad local minima of the nonconvex
// tracking cost (e.g. a prediction that loops around a sharp bend).
void GuideRollout(const Path& path, const Limits& lim, std::size_t segment_hint, Trajectory* tr) {
  const std::size_t n = tr->u.size();
  std::size_t seg = segment_hint;
  double s_prev = path.s[std::min(segment_hint, path.size() - 1)];
  Vec2 lo, hi;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec5& x = tr->x[k];
    const double reach = (k == 0 ? 0.0 : std::abs(x[V]) * lim.dt * 1.5) + 3.0;
    const LocalProjection pr = ProjectLocal(path, x[X], x[Y], seg > 0 ? seg - 1 : 0, s_prev + reach);
    seg = pr.segment;
    s_prev = pr.s;
    const double ld = 0.5 * std::max(x[V], 0.0) + 0.5;
    double tx, ty;
    path.PointAt(pr.s + ld, &tx, &ty);
    const double alpha = std::atan2(ty - x[Y], tx - x[X]) - x[TH];
    const double dist = std::max(std::hypot(tx - x[X], ty - x[Y]), 1e-6);
    const double delta = std::atan2(2.0 * lim.L * std::sin(alpha), dist);
    Vec2 u((delta - x[D]) / lim.dt, 2.0 * (pr.v_ref - x[V]) + pr.dvref_ds * x[V]);
    ControlBounds(lim, x, &lo, &hi);
    u = u.cwiseMax(lo).cwiseMin(hi);
    tr->u[k] = u;
    tr->x[k + 1] = Dynamics(lim, x, u);
  }
}

}  // namespace

MpcSolver::MpcSolver(const MpcParams& p) : p_(p) {
  const std::string err = p.Validate();
  if (!err.empty()) throw Error(err);
}

void MpcSolver::Reset() {
  u_.clear();
  x_.clear();
  warm_ = false;
  stats_ = MpcStats{};
}

void MpcSolver::Shift() {
  if (u_.empty()) return;
  u_.erase(u_.begin());
  u_.push_back(u_.empty() ? MpcControl{} : u_.back());
  if (!x_.empty()) x_.erase(x_.begin());
}

MpcControl MpcSolver::Solve(const Path& path, const VehicleParams& vp, const VehicleState& x0_state,
                            std::size_t segment_hint) {
  const auto t_start = std::chrono::steady_clock::now();
  int N = p_.horizon;
  {
    // Measured from the start of the car's segment, so the plan reaches at
    // least plan_past_end past the end; a car at rest is counted at the
    // plan's speed floor, which keeps its count finite.
    const double remaining = path.length() - path.s[std::min(segment_hint, path.size() - 1)];
    const double steps = std::ceil((remaining / std::max(x0_state.v, kMinPlanSpeed) + p_.plan_past_end) / vp.dt);
    if (steps < N) N = std::max(1, static_cast<int>(steps));
  }
  const Limits lim{vp.dt, vp.wheelbase, vp.max_steer(), vp.max_steer_rate(), vp.max_accel};
  const Weights w{p_.w_cte, p_.w_speed, p_.w_heading, p_.w_steer_rate, p_.w_accel, p_.terminal_weight};
  const int max_iter = warm_ ? p_.max_iterations : p_.cold_iterations;

  // Initial guesses: the shifted previous plan (or zero controls), and the
  // guide rollout below.
  if (!warm_) u_.assign(N, MpcControl{});
  else u_.resize(N, u_.empty() ? MpcControl{} : u_.back());

  Trajectory nom, cand;
  nom.x.resize(N + 1);
  nom.u.resize(N);
  cand.x.resize(N + 1);
  cand.u.resize(N);
  Vec2 lo, hi;
  nom.x[0] = ToVec(x0_state);
  for (int k = 0; k < N; ++k) {
    ControlBounds(lim, nom.x[k], &lo, &hi);
    Vec2 u(u_[k].steer_rate, u_[k].accel);
    u = u.cwiseMax(lo).cwiseMin(hi);
    nom.u[k] = u;
    nom.x[k + 1] = Dynamics(lim, nom.x[k], u);
  }
  Evaluate(path, w, lim, segment_hint, &nom);
  {
    // Start from the better of the shifted plan and the guide.
    cand.x[0] = nom.x[0];
    GuideRollout(path, lim, segment_hint, &cand);
    Evaluate(path, w, lim, segment_hint, &cand);
    if (!warm_ || cand.cost < nom.cost) std::swap(nom, cand);
  }
  stats_.initial_cost = nom.cost;

  std::vector<Vec2> kff(N);
  std::vector<Mat25> K(N);
  std::vector<Mat55> A(N);
  std::vector<Mat52> B(N);
  double mu = 1e-6;
  constexpr double kMuMin = 1e-8, kMuMax = 1e8;
  int it = 0;
  for (; it < max_iter; ++it) {
    // Derivatives along the nominal trajectory.
    for (int k = 0; k < N; ++k) Linearise(lim, nom.x[k], &A[k], &B[k]);
    // Backward pass, retried with more regularisation if a Q_uu is not PD.
    double dv1 = 0.0, dv2 = 0.0;
    bool ok = false;
    while (!ok) {
      Vec5 Vx;
      Mat55 Vxx;
      StateCostDerivatives(w, nom.x[N], nom.proj[N], w.terminal, &Vx, &Vxx);
      dv1 = dv2 = 0.0;
      ok = true;
      for (int k = N - 1; k >= 0; --k) {
        const Vec2 lu(2.0 * w.rate * nom.u[k][0] / (lim.max_rate * lim.max_rate),
                      2.0 * w.accel * nom.u[k][1] / (lim.max_accel * lim.max_accel));
        Mat22 luu = Mat22::Zero();
        luu(0, 0) = 2.0 * w.rate / (lim.max_rate * lim.max_rate);
        luu(1, 1) = 2.0 * w.accel / (lim.max_accel * lim.max_accel);
        Vec5 lx = Vec5::Zero();
        Mat55 lxx = Mat55::Zero();
        if (k > 0) StateCostDerivatives(w, nom.x[k], nom.proj[k], 1.0, &lx, &lxx);
        const Mat25 BtV = B[k].transpose() * Vxx;
        const Vec5 Qx = lx + A[k].transpose() * Vx;
        const Vec2 Qu = lu + B[k].transpose() * Vx;
        const Mat55 Qxx = lxx + A[k].transpose() * Vxx * A[k];
        Mat22 Quu = luu + BtV * B[k];
        const Mat25 Qux = BtV * A[k];
        Quu += mu * Mat22::Identity();
        ControlBounds(lim, nom.x[k], &lo, &hi);
        Vec2 d;
        bool fr[2] = {false, false};
        if (!BoxQp2(Quu, Qu, lo - nom.u[k], hi - nom.u[k], &d, fr)) {
          ok = false;
          break;
        }
        Mat25 Kk = Mat25::Zero();
        if (fr[0] && fr[1]) {
          Kk = -Quu.inverse() * Qux;
        } else if (fr[0]) {
          Kk.row(0) = -Qux.row(0) / Quu(0, 0);
        } else if (fr[1]) {
          Kk.row(1) = -Qux.row(1) / Quu(1, 1);
        }
        kff[k] = d;
        K[k] = Kk;
        dv1 += d.dot(Qu);
        dv2 += 0.5 * d.dot(Quu * d);
        Vx = Qx + Kk.transpose() * Quu * d + Kk.transpose() * Qu + Qux.transpose() * d;
        Vxx = Qxx + Kk.transpose() * Quu * Kk + Kk.transpose() * Qux + Qux.transpose() * Kk;
        Vxx = 0.5 * (Vxx + Vxx.transpose()).eval();
      }
      if (!ok) {
        mu = std::max(mu * 10.0, 1e-6);
        if (mu > kMuMax) break;
      }
    }
    if (!ok) break;
    // Converged: the best update changes the cost by (almost) nothing.
    if (-(dv1 + dv2) < p_.tolerance * std::max(nom.cost, 1e-12)) break;

    // Forward pass with a backtracking line search.
    bool accepted = false;
    for (double alpha = 1.0; alpha >= 1.0 / 64.0; alpha *= 0.5) {
      cand.x[0] = nom.x[0];
      for (int k = 0; k < N; ++k) {
        ControlBounds(lim, cand.x[k], &lo, &hi);
        Vec2 u = nom.u[k] + alpha * kff[k] + K[k] * (cand.x[k] - nom.x[k]);
        u = u.cwiseMax(lo).cwiseMin(hi);
        cand.u[k] = u;
        cand.x[k + 1] = Dynamics(lim, cand.x[k], u);
      }
      Evaluate(path, w, lim, segment_hint, &cand);
      const double expected = -(alpha * dv1 + alpha * alpha * dv2);
      if (cand.cost < nom.cost && (nom.cost - cand.cost) >= 1e-4 * expected) {
        accepted = true;
        break;
      }
    }
    if (accepted) {
      const double rel = (nom.cost - cand.cost) / std::max(nom.cost, 1e-12);
      std::swap(nom, cand);
      mu = std::max(mu / 4.0, kMuMin);
      if (rel < p_.tolerance) {
        ++it;
        break;
      }
    } else {
      mu = std::max(mu * 10.0, 1e-6);
      if (mu > kMuMax) break;
    }
  }

  u_.resize(N);
  x_.resize(N + 1);
  for (int k = 0; k < N; ++k) u_[k] = MpcControl{nom.u[k][0], nom.u[k][1]};
  for (int k = 0; k <= N; ++k) x_[k] = ToState(nom.x[k]);
  warm_ = true;
  stats_.iterations = it;
  stats_.cost = nom.cost;
  stats_.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return u_[0];
}

MpcController::MpcController(const MpcParams& p) : solver_(p) {}

void MpcController::Reset(const ControlInput& in) {
  solver_.Reset();
  predictor_.Configure(solver_.params().delay_compensation, in.vehicle.dt);
}

Action MpcController::Act(const ControlInput& in) {
  const VehicleParams& vp = in.vehicle;
  // With dead-time compensation the plan starts where the car will be when
  // this command reaches it.
  const VehicleState st = predictor_.active() ? predictor_.Predict(in.state, vp) : in.state;
  const MpcControl u = solver_.Solve(in.path, vp, st, in.projection.segment);
  // The plan keeps |delta| <= max_steer; the clamp only guards rounding.
  const double delta_req = std::clamp(st.delta + u.steer_rate * vp.dt, -vp.max_steer(), vp.max_steer());
  const Action a{std::clamp(delta_req / vp.max_steer(), -1.0, 1.0),
                 std::clamp(u.accel / vp.max_accel, -1.0, 1.0)};
  solver_.Shift();
  predictor_.Record(a);
  return a;
}

}  // namespace pf
