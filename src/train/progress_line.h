// The live progress line of `pathfollow train` and its time estimate.
//
// Why the estimate counts steps, not episodes: in the uniform-exploration
// phase an episode ends after ~20 steps (the car leaves the road), once the
// policy drives it lasts a whole track (~400 steps), so seconds per episode
// measured early underestimate the rest of the run several times. The
// estimate is therefore
//   remaining steps = remaining uniform episodes x their recent mean length
//                   + remaining learning episodes x their recent mean length
//                     (a full track's steps, from the config, until the
//                     first learning episode has been seen)
//   ETA = remaining steps / the pace (steps per wall second) of the current
//         phase, measured over this process's episodes of that phase only
//         (the learning phase's pace includes its validations).
// docs/training.md ("The progress line").
#pragma once

#include <deque>
#include <string>

#include "config/config.h"

namespace pf {

// What the estimate needs to know of the schedule.
struct ProgressPlan {
  int total_episodes = 0;
  int uniform_episodes = 0;       // the initial uniform-exploration episodes
  double full_track_steps = 0.0;  // steps of one completed track (a prior for learning episodes)
};

// The plan of a training config; full_track_steps from the reference time
// of the first validation tracks.
ProgressPlan PlanOfTraining(const Config& cfg);

// The last validation of the noise-free policy, as in validation.csv.
struct ValidationSnapshot {
  int episode = -1;  // -1: none yet
  int tracks = 0;
  int completed = 0;
  double avg_cte = 0.0;
  double avg_abs_dv = 0.0;
};

// The last row of validation.csv's rows (without the header, the trainer's
// RunState::validation_rows); episode -1 when there are none.
ValidationSnapshot LastValidation(const std::string& validation_rows);

class ProgressEstimator {
 public:
  explicit ProgressEstimator(const ProgressPlan& plan, std::size_t window = 50);

  // After each episode: how many episodes are done in the whole run, the
  // episode's steps, whether it was a uniform-exploration episode, and the
  // wall time of this process so far [s] (validations included).
  void AddEpisode(int episodes_done, int steps, bool uniform, double wall_seconds);

  // Seconds until the schedule ends; negative when not known yet (fewer
  // than two episodes of the current phase seen by this process).
  double EtaSeconds() const;
  // Steps per wall second of the current phase in this process (0: unknown).
  double PhasePace() const;

 private:
  struct Phase {
    int episodes = 0;
    long steps = 0;
    double first_wall = -1.0, last_wall = 0.0;
    long steps_at_first = 0;  // steps of the phase before the first timed episode ended
    std::deque<int> recent_steps;
  };
  double MeanRecentSteps(const Phase& p, double fallback) const;

  ProgressPlan plan_;
  std::size_t window_;
  int episodes_done_ = 0;
  bool current_uniform_ = true;
  Phase uniform_, learning_;
};

// The line itself (no line ends or terminal codes), e.g.
//   episode 1200/5000  epoch 2  noise  3105 steps/s  ETA 7m41s  last 50: return 80.1
//   cte 0.081 m  completed 93.0 %  validation@1200: 97/100 tracks, cte 0.071 m, |dv| 0.412 m/s
struct ProgressLineInfo {
  int episodes_done = 0, total_episodes = 0, epoch = 0;
  bool uniform = true;
  double steps_per_second = 0.0;
  double eta_seconds = -1.0;  // negative: unknown
  std::size_t recent_count = 0;
  double recent_return = 0.0, recent_cte = 0.0, recent_completed_pct = 0.0;
  ValidationSnapshot validation;
};
// The whole line (no width limit: a log file's line).
std::string FormatProgressLine(const ProgressLineInfo& info);
// The line in at most `width` characters, so a terminal never wraps it
// (a wrapped line is not erased by the next redraw, and the rows pile up).
// Fields are left out least important first:
//   the validation's cte and |dv|, the phase, the epoch, the recent
//   completion, the recent cte, the steps per second, the validation,
//   the recent return, the ETA;
// the episode count stays, cut to `width` if even it does not fit.
std::string FormatProgressLine(const ProgressLineInfo& info, std::size_t width);

// The columns of the terminal on file descriptor `fd` (ioctl TIOCGWINSZ),
// else $COLUMNS if it is a positive number, else 80.
std::size_t TerminalColumns(int fd);

// "7m41s", "1h02m", "?" for a negative value.
std::string FormatDuration(double seconds);

}  // namespace pf
