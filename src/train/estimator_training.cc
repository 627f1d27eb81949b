#include "train/estimator_training.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "common/error.h"
#include "common/io.h"
#include "common/rng.h"
#include "common/run_lock.h"
#include "env/env.h"
#include "nn/adam.h"
#include "nn/networks.h"
#include "nn/policy.h"
#include "train/trainer.h"

namespace pf {

namespace {

struct Samples {
  int inputs = 0;
  std::vector<float> x;       // inputs per window
  std::vector<float> y;       // 2 normalised targets per window
  std::vector<int> episode;   // the episode of each window
  std::size_t size() const { return episode.size(); }
};

// Drives `episodes` randomised training episodes, keeping every window.
void Collect(const Config& cfg, const EstimatorTrainOptions& o, int round,
             std::shared_ptr<const ActuatorEstimator> estimator, Samples* out) {
  PathFollowEnv env = MakeEnv(cfg);
  AdaptiveMpcController mpc(cfg.mpc, o.estimator, estimator, cfg.policy);
  std::uint64_t stream = o.seed * 7919 + static_cast<std::uint64_t>(round);
  Rng noise(Rng::SplitMix64(stream));
  for (int e = 0; e < o.episodes; ++e) {
    // Round r drives episodes r * episodes + e: new tracks and cars each round.
    const int index = round * o.episodes + e;
    const std::uint64_t seed = TrainEpisodeSeed(o.seed, index);
    const PerturbParams world = cfg.train.randomize.Draw(cfg.perturb, cfg.vehicle.dt, seed);
    env.SetPerturb(world);
    env.Reset(seed);
    mpc.Reset(env.control_input());
    const std::array<double, 2> target = EstimatorTargets(o.estimator, world.action_delay, world.steer_lag);
    while (!env.done()) {
      const Action own = mpc.Act(env.control_input());
      out->x.insert(out->x.end(), mpc.history().data(), mpc.history().data() + mpc.history().size());
      out->y.push_back(static_cast<float>(target[0]));
      out->y.push_back(static_cast<float>(target[1]));
      out->episode.push_back(index);
      Action sent = own;
      if (o.noise > 0)
        for (double& a : sent) a = std::clamp(a + o.noise * noise.Normal(), -1.0, 1.0);
      mpc.Sent(sent);
      env.Step(sent);
    }
  }
}

}  // namespace

EstimatorTrainSummary TrainEstimator(const Config& cfg, const EstimatorTrainOptions& o) {
  if (const std::string err = cfg.Validate(); !err.empty()) throw Error("config: " + err);
  if (!cfg.train.randomize.active())
    throw Error("train-estimator: train.randomize.probability is 0; the estimator learns from randomised cars");
  if (o.episodes < 10 || o.rounds < 1 || o.epochs < 1 || o.batch_size < 2 || !(o.lr > 0) || o.hidden < 2 ||
      o.estimator.window < 1 || !(o.noise >= 0))
    throw Error("train-estimator: episodes >= 10, rounds >= 1, epochs >= 1, batch >= 2, lr > 0, hidden >= 2 "
                "and noise >= 0 are needed");
  if (cfg.train.randomize.action_delay_max > o.estimator.max_delay + 1e-9 ||
      cfg.train.randomize.steer_lag_max > o.estimator.max_steer_lag + 1e-9)
    throw Error("train-estimator: train.randomize draws dead times or steering lags beyond what the estimator "
                "can output (" + FormatExact(o.estimator.max_delay) + " s, " +
                FormatExact(o.estimator.max_steer_lag) + " s)");
  MakeDirs(o.out_dir);
  const RunLock lock(o.out_dir);

  nn::ActorSettings as;
  as.obs_dim = o.estimator.inputs();
  as.hidden = o.hidden;
  as.head_hidden = std::max(1, o.hidden / 2);
  as.batch_norm = false;
  nn::Actor<float> net(as, o.batch_size);
  std::uint64_t stream = o.seed;
  Rng rng(Rng::SplitMix64(stream));
  net.Init(rng);
  nn::AdamParams ap;
  ap.lr = o.lr;
  nn::Adam<float> adam(net.params_size(), ap);

  Samples data;
  data.inputs = as.obs_dim;
  std::string log = "round,epoch,train_loss,heldout_delay_error_s,heldout_steer_lag_error_s\n";
  EstimatorTrainSummary summary;
  std::shared_ptr<const ActuatorEstimator> estimator;
  nn::Mat<float> xb(as.obs_dim, o.batch_size), grad(2, o.batch_size);
  for (int round = 0; round < o.rounds; ++round) {
    Collect(cfg, o, round, estimator, &data);
    // Every tenth episode is held out.
    std::vector<std::size_t> train, held;
    for (std::size_t i = 0; i < data.size(); ++i) (data.episode[i] % 10 == 9 ? held : train).push_back(i);
    if (train.size() < static_cast<std::size_t>(o.batch_size) || held.empty())
      throw Error("train-estimator: too few windows (" + std::to_string(data.size()) + ") for a batch of " +
                  std::to_string(o.batch_size));
    for (int epoch = 0; epoch < o.epochs; ++epoch) {
      for (std::size_t i = train.size(); i > 1; --i) std::swap(train[i - 1], train[rng.Below(i)]);
      double loss_sum = 0.0;
      long batches = 0;
      for (std::size_t b = 0; b + static_cast<std::size_t>(o.batch_size) <= train.size(); b += o.batch_size) {
        for (int k = 0; k < o.batch_size; ++k) {
          const std::size_t s = train[b + static_cast<std::size_t>(k)];
          for (int r = 0; r < as.obs_dim; ++r) xb(r, k) = data.x[s * static_cast<std::size_t>(as.obs_dim) + r];
        }
        net.Forward(xb, nn::BnMode::kTrain);
        const auto out = net.output(o.batch_size);
        double loss = 0.0;
        for (int k = 0; k < o.batch_size; ++k) {
          const std::size_t s = train[b + static_cast<std::size_t>(k)];
          for (int j = 0; j < 2; ++j) {
            const float d = out(j, k) - data.y[2 * s + j];
            loss += static_cast<double>(d) * d;
            grad(j, k) = 2.0f * d / static_cast<float>(2 * o.batch_size);
          }
        }
        net.Backward(grad);
        adam.Step(net.params(), net.grads());
        loss_sum += loss / (2.0 * o.batch_size);
        ++batches;
      }
      // The held-out error in seconds.
      estimator = std::make_shared<const ActuatorEstimator>(nn::ToTensors(net), o.estimator);
      double err_delay = 0.0, err_lag = 0.0;
      for (std::size_t s : held) {
        const std::array<double, 2> est =
            estimator->Estimate(data.x.data() + s * static_cast<std::size_t>(as.obs_dim));
        const float y[2] = {data.y[2 * s], data.y[2 * s + 1]};
        const std::array<double, 2> truth = EstimatorValues(o.estimator, y);
        err_delay += std::abs(est[0] - truth[0]);
        err_lag += std::abs(est[1] - truth[1]);
      }
      summary.delay_error = err_delay / static_cast<double>(held.size());
      summary.steer_lag_error = err_lag / static_cast<double>(held.size());
      log += std::to_string(round + 1) + "," + std::to_string(epoch + 1) + "," +
             FormatFixed(loss_sum / std::max<long>(batches, 1), 6) + "," + FormatFixed(summary.delay_error, 4) + "," +
             FormatFixed(summary.steer_lag_error, 4) + "\n";
    }
    std::fprintf(stderr, "train-estimator: round %d: %zu windows, held-out mean error %.3f s dead time, %.3f s "
                         "steering lag\n",
                 round + 1, data.size(), summary.delay_error, summary.steer_lag_error);
  }
  summary.windows = static_cast<long>(data.size());
  summary.file = o.out_dir + "/policy.safetensors";
  WriteFileAtomic(o.out_dir + "/estimator.csv", log);
  WriteFileAtomic(o.out_dir + "/config.toml", ConfigToToml(cfg));
  SaveTensorFile(ExportAdaptiveMpc(nn::ToTensors(net), o.estimator, cfg.mpc, ConfigToToml(cfg)), summary.file);
  return summary;
}

}  // namespace pf
