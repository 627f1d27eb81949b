#include "train/progress_line.h"

#include <sys/ioctl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "train/trainer.h"
#include "track/path.h"

namespace pf {

namespace {

// Enough tracks for a stable mean, few enough to cost milliseconds.
constexpr int kPlanTracks = 5;

}  // namespace

ProgressPlan PlanOfTraining(const Config& cfg) {
  ProgressPlan plan;
  plan.total_episodes = cfg.train.epochs * cfg.train.episodes_per_epoch;
  plan.uniform_episodes = std::clamp(cfg.train.initial_explore_episodes, 0, plan.total_episodes);
  double seconds = 0.0;
  for (int i = 0; i < kPlanTracks; ++i)
    seconds += GeneratePath(kValidationSeedBase + static_cast<std::uint64_t>(i), cfg.path, cfg.vehicle).ReferenceTime();
  plan.full_track_steps = seconds / kPlanTracks / cfg.vehicle.dt;
  return plan;
}

ValidationSnapshot LastValidation(const std::string& validation_rows) {
  ValidationSnapshot v;
  std::size_t end = validation_rows.find_last_not_of("\r\n");
  if (end == std::string::npos) return v;
  const std::size_t begin = validation_rows.find_last_of('\n', end);
  const std::string line = validation_rows.substr(begin == std::string::npos ? 0 : begin + 1, end + 1 - (begin == std::string::npos ? 0 : begin + 1));
  // Columns of validation.csv: episode, tracks, tracks_completed,
  // reward_per_step, table1_score, avg_cte, avg_max_cte, max_cte,
  // avg_abs_dv, avg_max_abs_dv, best.
  std::vector<std::string> cells;
  std::istringstream in(line);
  for (std::string c; std::getline(in, c, ',');) cells.push_back(c);
  if (cells.size() < 9) return v;
  char* stop = nullptr;
  v.episode = static_cast<int>(std::strtol(cells[0].c_str(), &stop, 10));
  v.tracks = static_cast<int>(std::strtol(cells[1].c_str(), &stop, 10));
  v.completed = static_cast<int>(std::strtol(cells[2].c_str(), &stop, 10));
  v.avg_cte = std::strtod(cells[5].c_str(), &stop);
  v.avg_abs_dv = std::strtod(cells[8].c_str(), &stop);
  return v;
}

ProgressEstimator::ProgressEstimator(const ProgressPlan& plan, std::size_t window)
    : plan_(plan), window_(std::max<std::size_t>(window, 1)) {}

void ProgressEstimator::AddEpisode(int episodes_done, int steps, bool uniform, double wall_seconds) {
  episodes_done_ = episodes_done;
  current_uniform_ = uniform;
  Phase& p = uniform ? uniform_ : learning_;
  if (p.first_wall < 0.0) {
    // The phase's clock starts when its first episode (in this process)
    // ends: that episode's own duration is not known.
    p.first_wall = wall_seconds;
    p.steps_at_first = p.steps + steps;
  }
  ++p.episodes;
  p.steps += steps;
  p.last_wall = wall_seconds;
  p.recent_steps.push_back(steps);
  if (p.recent_steps.size() > window_) p.recent_steps.pop_front();
}

double ProgressEstimator::MeanRecentSteps(const Phase& p, double fallback) const {
  if (p.recent_steps.empty()) return fallback;
  double sum = 0.0;
  for (int s : p.recent_steps) sum += s;
  return sum / static_cast<double>(p.recent_steps.size());
}

double ProgressEstimator::PhasePace() const {
  const Phase& p = current_uniform_ ? uniform_ : learning_;
  const double seconds = p.last_wall - p.first_wall;
  if (p.episodes < 2 || seconds <= 0.0) return 0.0;
  return static_cast<double>(p.steps - p.steps_at_first) / seconds;
}

double ProgressEstimator::EtaSeconds() const {
  const double pace = PhasePace();
  if (pace <= 0.0) return -1.0;
  const int done = std::clamp(episodes_done_, 0, plan_.total_episodes);
  const int uniform_left = std::max(0, plan_.uniform_episodes - done);
  const int learning_left = plan_.total_episodes - done - uniform_left;
  const double steps_left = uniform_left * MeanRecentSteps(uniform_, plan_.full_track_steps) +
                            learning_left * MeanRecentSteps(learning_, plan_.full_track_steps);
  return steps_left / pace;
}

std::string FormatDuration(double seconds) {
  if (!(seconds >= 0.0) || !std::isfinite(seconds)) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  return buf;
}

namespace {

// The line's fields in display order; `drop` is the order of leaving out
// (0 first), and the validation has a short form before it goes.
struct LineField {
  std::string text;
  int drop;
};

constexpr int kNeverDropped = 1 << 30;

std::vector<LineField> LineFields(const ProgressLineInfo& i, bool short_validation) {
  char buf[160];
  std::vector<LineField> f;
  std::snprintf(buf, sizeof buf, "episode %d/%d", i.episodes_done, i.total_episodes);
  f.push_back({buf, kNeverDropped});
  std::snprintf(buf, sizeof buf, "epoch %d", i.epoch);
  f.push_back({buf, 1});
  f.push_back({i.uniform ? "uniform" : "noise", 0});
  std::snprintf(buf, sizeof buf, "%.0f steps/s", i.steps_per_second);
  f.push_back({buf, 4});
  f.push_back({"ETA " + FormatDuration(i.eta_seconds), 7});
  std::snprintf(buf, sizeof buf, "last %zu: return %.1f", i.recent_count, i.recent_return);
  f.push_back({buf, 6});
  std::snprintf(buf, sizeof buf, "cte %.3f m", i.recent_cte);
  f.push_back({buf, 3});
  std::snprintf(buf, sizeof buf, "completed %.1f %%", i.recent_completed_pct);
  f.push_back({buf, 2});
  if (i.validation.episode >= 0) {
    if (short_validation)
      std::snprintf(buf, sizeof buf, "validation@%d: %d/%d tracks", i.validation.episode, i.validation.completed,
                    i.validation.tracks);
    else
      std::snprintf(buf, sizeof buf, "validation@%d: %d/%d tracks, cte %.3f m, |dv| %.3f m/s", i.validation.episode,
                    i.validation.completed, i.validation.tracks, i.validation.avg_cte, i.validation.avg_abs_dv);
    f.push_back({buf, 5});
  }
  return f;
}

// The fields whose drop rank is at least `keep_from`, joined by two spaces.
std::string Join(const std::vector<LineField>& fields, int keep_from) {
  std::string line;
  for (const LineField& f : fields) {
    if (f.drop < keep_from) continue;
    if (!line.empty()) line += "  ";
    line += f.text;
  }
  return line;
}

}  // namespace

std::string FormatProgressLine(const ProgressLineInfo& i) { return Join(LineFields(i, false), 0); }

std::string FormatProgressLine(const ProgressLineInfo& i, std::size_t width) {
  std::string line = Join(LineFields(i, false), 0);
  if (line.size() <= width) return line;
  // First the validation's short form, then the fields one by one.
  const std::vector<LineField> fields = LineFields(i, true);
  for (int keep_from = 0; keep_from <= 8; ++keep_from) {
    line = Join(fields, keep_from);
    if (line.size() <= width) return line;
  }
  return line.substr(0, width);
}

std::size_t TerminalColumns(int fd) {
  struct winsize ws {};
  if (::ioctl(fd, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) return ws.ws_col;
  if (const char* columns = std::getenv("COLUMNS")) {
    char* end = nullptr;
    const long n = std::strtol(columns, &end, 10);
    if (end != columns && *end == '\0' && n > 0 && n < 100000) return static_cast<std::size_t>(n);
  }
  return 80;
}

}  // namespace pf
