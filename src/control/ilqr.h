// The MPC's optimiser: iLQR (Gauss-Newton DDP) with box-constrained
// controls in the manner of control-limited DDP (Tassa, Mansard, Todorov
// 2014), over any prediction model of control/mpc_model.h.
//
// Solve runs the method's steps by name:
//   Rollout        the controls through the model, clamped to its bounds
//   Evaluate       projections onto the path and the cost (control/mpc.h)
//   Linearise      the model's Jacobians along the nominal trajectory
//   BackwardPass   the quadratic value function backwards; each step solves
//                  the 2-D box QP of the control update exactly (by its
//                  active sets) and leaves the clamped directions out of the
//                  feedback gain
//   LineSearch     backtracking on the step of the forward pass, which clamps
//                  to the bounds at the new state
//   regularisation Levenberg-Marquardt on Q_uu: more after a failed backward
//                  pass or line search, less after an accepted step
// Each control step is warm-started from the previous plan shifted by one
// step, or from a pure-pursuit guide rollout where that is better. The
// workspace is sized once, for the longest horizon: no Solve allocates.
// MpcStats says why the last solve stopped, the way Ceres'
// Solver::Summary does.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "control/mpc_model.h"
#include "track/local_projection.h"
#include "track/path.h"

namespace pf {

struct MpcParams;

// Why a solve stopped.
enum class MpcTermination {
  kConverged,            // the predicted or the achieved relative decrease fell below mpc.tolerance
  kIterationLimit,       // mpc.max_iterations (mpc.cold_iterations for a cold start) reached
  kLineSearchFailed,     // no step of the line search decreased the cost enough, at the largest regularisation
  kRegularisationLimit,  // Q_uu was not positive definite even at the largest regularisation
};
const char* MpcTerminationName(MpcTermination t);

struct MpcStats {
  int iterations = 0;         // iLQR iterations of the last solve
  double cost = 0.0;          // cost of the returned plan
  double initial_cost = 0.0;  // cost of the warm start
  double solve_seconds = 0.0;
  MpcTermination termination = MpcTermination::kIterationLimit;
  // One line: why it stopped, with the numbers (made on demand: a solve
  // allocates nothing).
  std::string message() const;
};

// The cost weights (control/mpc.h documents the cost).
struct MpcWeights {
  double cte, speed, heading, rate, accel, terminal;
};

// The optimiser's settings, from MpcParams.
struct IlqrSettings {
  int horizon, max_iterations, cold_iterations;
  double tolerance, plan_past_end;
  MpcWeights weights;
};

namespace ilqr {

// A rollout of a model: states, the controls actually applied, the
// projections of the states onto the path and the cost.
template <int NX>
struct Trajectory {
  std::vector<Eigen::Matrix<double, NX, 1>> x;  // N + 1
  std::vector<MpcVec2> u;                       // N
  std::vector<LocalProjection> proj;            // N + 1 (proj[0] unused for the cost)
  double cost = 0.0;
  void Reserve(int n) {
    x.reserve(n + 1);
    u.reserve(n);
    proj.reserve(n + 1);
  }
  void Resize(int n) {
    x.resize(n + 1);
    u.resize(n);
  }
};

// The state cost's terms at a state: the cross-track error, the heading
// error against the path's smoothed heading and the speed error.
template <int NX>
double StateCost(const MpcWeights& w, const Eigen::Matrix<double, NX, 1>& x, const LocalProjection& pr,
                 double scale) {
  const double e = pr.lateral;
  const double eh = WrapAngle(x[2] - pr.heading_smooth);
  const double ev = x[3] - pr.v_ref;
  return scale * (w.cte * e * e + w.speed * ev * ev + w.heading * eh * eh);
}

inline double ControlCost(const MpcWeights& w, const MpcLimits& lim, const MpcVec2& u) {
  const double r = u[0] / lim.max_rate, a = u[1] / lim.max_accel;
  return w.rate * r * r + w.accel * a * a;
}

// Projects every state of the trajectory, each searching forward from the
// previous one, and sums the cost.
template <int NX>
void Evaluate(const Path& path, const MpcWeights& w, const MpcLimits& lim, std::size_t segment_hint,
              Trajectory<NX>* tr) {
  const std::size_t n = tr->u.size();
  tr->proj.resize(n + 1);
  std::size_t seg = segment_hint;
  double s_prev = path.s[std::min(segment_hint, path.size() - 1)];
  double cost = 0.0;
  for (std::size_t k = 0; k <= n; ++k) {
    const auto& x = tr->x[k];
    const std::size_t first = seg > 0 ? seg - 1 : 0;
    const double reach = std::abs(x[3]) * lim.dt * (k == 0 ? 0.0 : 1.5) + 3.0 +
                         (k == 0 ? 0.0 : std::abs(tr->proj[k - 1].lateral));
    const LocalProjection pr = ProjectLocal(path, x[0], x[1], first, s_prev + reach);
    tr->proj[k] = pr;
    seg = pr.segment;
    s_prev = pr.s;
    if (k > 0) cost += StateCost<NX>(w, x, pr, k == n ? w.terminal : 1.0);
    if (k < n) cost += ControlCost(w, lim, tr->u[k]);
  }
  tr->cost = cost;
}

// Gauss-Newton gradient and Hessian of the state cost at a state.
template <int NX>
void StateCostDerivatives(const MpcWeights& w, const Eigen::Matrix<double, NX, 1>& x, const LocalProjection& pr,
                          double scale, Eigen::Matrix<double, NX, 1>* lx, Eigen::Matrix<double, NX, NX>* lxx) {
  using V = Eigen::Matrix<double, NX, 1>;
  lx->setZero();
  lxx->setZero();
  // Cross-track error: e = n . (p - p_proj), n the left normal.
  V je = V::Zero();
  je[0] = -pr.ty;
  je[1] = pr.tx;
  // Heading error.
  V jh = V::Zero();
  jh[2] = 1.0;
  // Speed error v - v_ref(s(p)), ds/dp = tangent.
  V jv = V::Zero();
  jv[3] = 1.0;
  jv[0] = -pr.dvref_ds * pr.tx;
  jv[1] = -pr.dvref_ds * pr.ty;
  const double e = pr.lateral;
  const double eh = WrapAngle(x[2] - pr.heading_smooth);
  const double ev = x[3] - pr.v_ref;
  *lx = 2.0 * scale * (w.cte * e * je + w.heading * eh * jh + w.speed * ev * jv);
  *lxx = 2.0 * scale *
         (w.cte * je * je.transpose() + w.heading * jh * jh.transpose() + w.speed * jv * jv.transpose());
}

// min 0.5 d'Hd + g'd  s.t.  lo <= d <= hi, exactly, by trying every active
// set of the two dimensions (each free, at its lower or at its upper bound).
// Returns false if H is not positive definite. free[i] tells which
// dimensions are not at a bound in the solution.
inline bool BoxQp2(const Eigen::Matrix2d& H, const MpcVec2& g, const MpcVec2& lo, const MpcVec2& hi, MpcVec2* d,
            bool free[2]) {
  const double det = H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0);
  if (!(H(0, 0) > 0.0 && H(1, 1) > 0.0 && det > 0.0)) return false;
  double best = std::numeric_limits<double>::infinity();
  constexpr double kEps = 1e-12;
  for (int m0 = 0; m0 < 3; ++m0) {  // 0 free, 1 lower, 2 upper
    for (int m1 = 0; m1 < 3; ++m1) {
      MpcVec2 c;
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


}  // namespace ilqr

template <class Model>
class IlqrSolver {
 public:
  static constexpr int NX = Model::kStates;
  using State = typename Model::State;
  using MatXX = Eigen::Matrix<double, NX, NX>;
  using MatUX = Eigen::Matrix<double, 2, NX>;
  using MatXU = Eigen::Matrix<double, NX, 2>;

  // The workspace for horizons up to s.horizon (mpc.horizon).
  explicit IlqrSolver(const IlqrSettings& s) : s_(s) {
    const int n = s.horizon;
    nom_.Reserve(n);
    cand_.Reserve(n);
    kff_.resize(n);
    K_.resize(n);
    jac_.resize(n);
    u_.reserve(n);
    x_.reserve(n + 1);
  }

  // Forgets the plan: the next Solve starts cold and runs cold_iterations.
  void Reset() {
    u_.clear();
    x_.clear();
    warm_ = false;
    stats_ = MpcStats{};
  }

  // Drops the first control of the plan (it has been applied) so that the
  // next Solve starts from the rest, shifted by one step.
  void Shift() {
    if (u_.empty()) return;
    u_.erase(u_.begin());
    u_.push_back(u_.empty() ? MpcVec2::Zero() : u_.back());
    if (!x_.empty()) x_.erase(x_.begin());
  }

  // Plans from x0 on `path` with the model; `segment_hint` is a path segment
  // at or behind the rear axle's projection. Returns the first control of
  // the plan; plan() then holds its controls and states() its states
  // (states()[0] = x0).
  MpcVec2 Solve(const Model& m, const Path& path, const State& x0, std::size_t segment_hint) {
    const auto t_start = std::chrono::steady_clock::now();
    const MpcLimits& lim = m.limits();
    const int N = Horizon(path, lim, x0, segment_hint);
    const int max_iter = warm_ ? s_.max_iterations : s_.cold_iterations;
    InitialGuess(m, path, x0, segment_hint, N);
    stats_.initial_cost = nom_.cost;

    double mu = 1e-6;
    int it = 0;
    stats_.termination = MpcTermination::kIterationLimit;
    for (; it < max_iter; ++it) {
      Linearise(m, N);
      double dv1 = 0.0, dv2 = 0.0;
      if (!BackwardPassRegularised(m, N, &mu, &dv1, &dv2)) {
        stats_.termination = MpcTermination::kRegularisationLimit;
        break;
      }
      // Converged: the best update changes the cost by (almost) nothing.
      if (-(dv1 + dv2) < s_.tolerance * std::max(nom_.cost, 1e-12)) {
        stats_.termination = MpcTermination::kConverged;
        break;
      }
      if (LineSearch(m, path, segment_hint, N, dv1, dv2)) {
        const double rel = (nom_.cost - cand_.cost) / std::max(nom_.cost, 1e-12);
        std::swap(nom_, cand_);
        mu = std::max(mu / 4.0, kMuMin);  // regularisation: less after an accepted step
        if (rel < s_.tolerance) {
          ++it;
          stats_.termination = MpcTermination::kConverged;
          break;
        }
      } else {
        mu = std::max(mu * 10.0, 1e-6);  // regularisation: more after a failed line search
        if (mu > kMuMax) {
          stats_.termination = MpcTermination::kLineSearchFailed;
          break;
        }
      }
    }
    Finish(N, it, t_start);
    return u_[0];
  }

  const std::vector<MpcVec2>& plan() const { return u_; }
  const std::vector<State>& states() const { return x_; }
  const MpcStats& stats() const { return stats_; }
  const IlqrSettings& settings() const { return s_; }

 private:
  static constexpr double kMuMin = 1e-8, kMuMax = 1e8;

  // The horizon: the full one, or, near the path's end, plan_past_end past
  // the time the car gets there at its speed (at least one step). Measured
  // from the start of the car's segment; a car at rest is counted at the
  // plan's speed floor, which keeps the count finite.
  int Horizon(const Path& path, const MpcLimits& lim, const State& x0, std::size_t segment_hint) const {
    int N = s_.horizon;
    const double remaining = path.length() - path.s[std::min(segment_hint, path.size() - 1)];
    const double steps = std::ceil((remaining / std::max(x0[3], kMpcMinPlanSpeed) + s_.plan_past_end) / lim.dt);
    if (steps < N) N = std::max(1, static_cast<int>(steps));
    return N;
  }

  // The controls through the model from x[0], clamped to the bounds.
  void Rollout(const Model& m, const std::vector<MpcVec2>& controls, ilqr::Trajectory<NX>* tr, int N) const {
    MpcVec2 lo, hi;
    for (int k = 0; k < N; ++k) {
      m.Bounds(tr->x[k], &lo, &hi);
      const MpcVec2 u = controls[k].cwiseMax(lo).cwiseMin(hi);
      tr->u[k] = u;
      tr->x[k + 1] = m.Step(tr->x[k], u);
    }
  }

  // The better of the shifted previous plan (zero controls on a cold start)
  // and the guide rollout, as the nominal trajectory.
  void InitialGuess(const Model& m, const Path& path, const State& x0, std::size_t segment_hint, int N) {
    if (!warm_) u_.assign(N, MpcVec2::Zero());
    else u_.resize(N, u_.empty() ? MpcVec2::Zero() : u_.back());
    nom_.Resize(N);
    cand_.Resize(N);
    nom_.x[0] = x0;
    Rollout(m, u_, &nom_, N);
    ilqr::Evaluate<NX>(path, s_.weights, m.limits(), segment_hint, &nom_);
    cand_.x[0] = nom_.x[0];
    GuideRollout(m, path, segment_hint, &cand_);
    ilqr::Evaluate<NX>(path, s_.weights, m.limits(), segment_hint, &cand_);
    if (!warm_ || cand_.cost < nom_.cost) std::swap(nom_, cand_);
  }

  // A second initial guess: the plan of a pure-pursuit steering law
  // (look-ahead 0.5 s * v + 0.5 m, the tuned defaults of pure_pursuit.h)
  // with the speed controller's feed-forward, rolled out through the model.
  // It keeps the first solve of an episode (which has no previous plan) and
  // any step whose shifted plan has become poor out of the bad local minima
  // of the nonconvex tracking cost (e.g. a prediction that loops around a
  // sharp bend). The steering law asks for an angle; the model's state
  // holds the angle the rate acts on (the commanded one where the steering
  // lags), and the guide steers it there.
  void GuideRollout(const Model& m, const Path& path, std::size_t segment_hint, ilqr::Trajectory<NX>* tr) const {
    const MpcLimits& lim = m.limits();
    const std::size_t n = tr->u.size();
    std::size_t seg = segment_hint;
    double s_prev = path.s[std::min(segment_hint, path.size() - 1)];
    MpcVec2 lo, hi;
    for (std::size_t k = 0; k < n; ++k) {
      const State& x = tr->x[k];
      const double reach = (k == 0 ? 0.0 : std::abs(x[3]) * lim.dt * 1.5) + 3.0;
      const LocalProjection pr = ProjectLocal(path, x[0], x[1], seg > 0 ? seg - 1 : 0, s_prev + reach);
      seg = pr.segment;
      s_prev = pr.s;
      const double ld = 0.5 * std::max(x[3], 0.0) + 0.5;
      double tx, ty;
      path.PointAt(pr.s + ld, &tx, &ty);
      const double alpha = std::atan2(ty - x[1], tx - x[0]) - x[2];
      const double dist = std::max(std::hypot(tx - x[0], ty - x[1]), 1e-6);
      const double delta = std::atan2(2.0 * lim.L * std::sin(alpha), dist);
      MpcVec2 u((delta - x[Model::kSteerCommand]) / lim.dt, 2.0 * (pr.v_ref - x[3]) + pr.dvref_ds * x[3]);
      m.Bounds(x, &lo, &hi);
      u = u.cwiseMax(lo).cwiseMin(hi);
      tr->u[k] = u;
      tr->x[k + 1] = m.Step(x, u);
    }
  }

  // The model's Jacobians along the nominal trajectory.
  void Linearise(const Model& m, int N) {
    for (int k = 0; k < N; ++k) m.Linearise(nom_.x[k], nom_.u[k], &jac_[k]);
  }

  // The backward pass, retried with more regularisation while a Q_uu is not
  // positive definite; false if the regularisation limit is passed.
  bool BackwardPassRegularised(const Model& m, int N, double* mu, double* dv1, double* dv2) {
    while (!BackwardPass(m, N, *mu, dv1, dv2)) {
      *mu = std::max(*mu * 10.0, 1e-6);
      if (*mu > kMuMax) return false;
    }
    return true;
  }

  // One backward pass with regularisation mu: the feed-forward steps kff_
  // and gains K_, and the expected cost change dv1 (linear) + dv2
  // (quadratic) of the full step. False where a Q_uu is not positive
  // definite.
  bool BackwardPass(const Model& m, int N, double mu, double* dv1, double* dv2) {
    const MpcWeights& w = s_.weights;
    const MpcLimits& lim = m.limits();
    using Vec = State;
    Vec Vx;
    MatXX Vxx;
    ilqr::StateCostDerivatives<NX>(w, nom_.x[N], nom_.proj[N], w.terminal, &Vx, &Vxx);
    *dv1 = *dv2 = 0.0;
    MpcVec2 lo, hi;
    for (int k = N - 1; k >= 0; --k) {
      const MatXX& A = jac_[k].A;
      const MatXU& B = jac_[k].B;
      const MpcVec2 lu(2.0 * w.rate * nom_.u[k][0] / (lim.max_rate * lim.max_rate),
                       2.0 * w.accel * nom_.u[k][1] / (lim.max_accel * lim.max_accel));
      Eigen::Matrix2d luu = Eigen::Matrix2d::Zero();
      luu(0, 0) = 2.0 * w.rate / (lim.max_rate * lim.max_rate);
      luu(1, 1) = 2.0 * w.accel / (lim.max_accel * lim.max_accel);
      Vec lx = Vec::Zero();
      MatXX lxx = MatXX::Zero();
      if (k > 0) ilqr::StateCostDerivatives<NX>(w, nom_.x[k], nom_.proj[k], 1.0, &lx, &lxx);
      const MatUX BtV = B.transpose() * Vxx;
      const Vec Qx = lx + A.transpose() * Vx;
      const MpcVec2 Qu = lu + B.transpose() * Vx;
      const MatXX Qxx = lxx + A.transpose() * Vxx * A;
      Eigen::Matrix2d Quu = luu + BtV * B;
      const MatUX Qux = BtV * A;
      Quu += mu * Eigen::Matrix2d::Identity();
      m.Bounds(nom_.x[k], &lo, &hi);
      MpcVec2 d;
      bool fr[2] = {false, false};
      if (!ilqr::BoxQp2(Quu, Qu, lo - nom_.u[k], hi - nom_.u[k], &d, fr)) return false;
      MatUX Kk = MatUX::Zero();
      if (fr[0] && fr[1]) {
        Kk = -Quu.inverse() * Qux;
      } else if (fr[0]) {
        Kk.row(0) = -Qux.row(0) / Quu(0, 0);
      } else if (fr[1]) {
        Kk.row(1) = -Qux.row(1) / Quu(1, 1);
      }
      kff_[k] = d;
      K_[k] = Kk;
      *dv1 += d.dot(Qu);
      *dv2 += 0.5 * d.dot(Quu * d);
      Vx = Qx + Kk.transpose() * Quu * d + Kk.transpose() * Qu + Qux.transpose() * d;
      Vxx = Qxx + Kk.transpose() * Quu * Kk + Kk.transpose() * Qux + Qux.transpose() * Kk;
      Vxx = 0.5 * (Vxx + Vxx.transpose()).eval();
    }
    return true;
  }

  // The forward pass with a backtracking line search: cand_ becomes the
  // first step (alpha = 1, 1/2, ..., 1/64) that decreases the cost by at
  // least 1e-4 of the decrease the quadratic model expects.
  bool LineSearch(const Model& m, const Path& path, std::size_t segment_hint, int N, double dv1, double dv2) {
    MpcVec2 lo, hi;
    for (double alpha = 1.0; alpha >= 1.0 / 64.0; alpha *= 0.5) {
      cand_.x[0] = nom_.x[0];
      for (int k = 0; k < N; ++k) {
        m.Bounds(cand_.x[k], &lo, &hi);
        MpcVec2 u = nom_.u[k] + alpha * kff_[k] + K_[k] * (cand_.x[k] - nom_.x[k]);
        u = u.cwiseMax(lo).cwiseMin(hi);
        cand_.u[k] = u;
        cand_.x[k + 1] = m.Step(cand_.x[k], u);
      }
      ilqr::Evaluate<NX>(path, s_.weights, m.limits(), segment_hint, &cand_);
      const double expected = -(alpha * dv1 + alpha * alpha * dv2);
      if (cand_.cost < nom_.cost && (nom_.cost - cand_.cost) >= 1e-4 * expected) return true;
    }
    return false;
  }

  // The plan and the statistics of the solve.
  void Finish(int N, int it, std::chrono::steady_clock::time_point t_start) {
    u_.resize(N);
    x_.resize(N + 1);
    for (int k = 0; k < N; ++k) u_[k] = nom_.u[k];
    for (int k = 0; k <= N; ++k) x_[k] = nom_.x[k];
    warm_ = true;
    stats_.iterations = it;
    stats_.cost = nom_.cost;
    stats_.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  }

  IlqrSettings s_;
  std::vector<MpcVec2> u_;  // the plan
  std::vector<State> x_;    // its states
  bool warm_ = false;
  MpcStats stats_;
  // Workspace, sized in the constructor.
  ilqr::Trajectory<NX> nom_, cand_;
  std::vector<MpcVec2> kff_;
  std::vector<MatUX> K_;
  std::vector<MpcJacobians<NX>> jac_;
};

}  // namespace pf
