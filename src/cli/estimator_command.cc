#include "cli/estimator_command.h"

#include <cstdio>
#include <memory>

#include "cli/options.h"
#include "train/estimator_training.h"

namespace pf::cli {

namespace {

struct EstimatorOptions {
  EstimatorTrainOptions train;
  std::optional<int> episodes, rounds, epochs, window;
  ConfigOptions config;
};

int RunTrainEstimator(EstimatorOptions& o) {
  const Config cfg = o.config.Resolve();
  if (o.episodes) o.train.episodes = *o.episodes;
  if (o.rounds) o.train.rounds = *o.rounds;
  if (o.epochs) o.train.epochs = *o.epochs;
  if (o.window) o.train.estimator.window = *o.window;
  const EstimatorTrainSummary s = TrainEstimator(cfg, o.train);
  std::printf("wrote %s (%ld windows; held-out mean error %.3f s dead time, %.3f s steering lag)\n",
              s.file.c_str(), s.windows, s.delay_error, s.steer_lag_error);
  return 0;
}

}  // namespace

Command AddTrainEstimatorCommand(CLI::App& root) {
  auto o = std::make_shared<EstimatorOptions>();
  CLI::App* app = root.add_subcommand(
      "train-estimator", "train the adaptive MPC's actuator estimator on randomised cars ([train.randomize]); "
                         "writes DIR/policy.safetensors, which eval --policy drives");
  app->add_option("--out", o->train.out_dir, "output folder")->type_name("DIR")->required();
  app->add_option("--seed", o->train.seed, "seed of the episodes and the network, 0..999999 (default 1)")
      ->type_name("S")
      ->check(IntegerIn(0, 999999));
  AddCountOption(*app, "--episodes", o->episodes, 100000, "training episodes per round (default 300)");
  AddCountOption(*app, "--rounds", o->rounds, 20, "rounds of driving and fitting (default 2)");
  AddCountOption(*app, "--epochs", o->epochs, 10000, "passes over the windows per round (default 30)");
  AddCountOption(*app, "--window", o->window, 200, "past steps the estimator reads (default 16)");
  app->add_option("--warmup", o->train.estimator.warmup,
                  "steps of an episode before the estimate replaces the told actuator (default 8)")
      ->type_name("N")
      ->check(IntegerIn(0, 10000));
  AddConfigOptions(*app, o->config, "train.randomize.action_delay_max=0.3");
  return {app, [o] { return RunTrainEstimator(*o); }};
}

}  // namespace pf::cli
