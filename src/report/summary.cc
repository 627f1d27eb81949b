#include "report/summary.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/io.h"
#include "common/csv.h"
#include "report/seed_stats.h"
#include "report/svg_plot.h"
#include "common/json_strict.h"

namespace pf {

namespace {

double Num(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number()) throw Error(where + ": missing number '" + key + "'");
  return j[key].get<double>();
}

// The last row of progress.csv: wall_s and total_steps.
void ReadProgressEnd(const std::string& file, RunSummary* r) {
  const Csv csv = ReadCsv(file);
  if (csv.rows.empty()) throw Error(file + ": no episode rows");
  const double wall = csv.Column("wall_s", file).back(), steps = csv.Column("total_steps", file).back();
  if (!std::isfinite(wall) || !std::isfinite(steps))
    throw Error(file + ": last row: wall_s or total_steps is not a number");
  // Checked before the conversion to an integer (out of range it is undefined).
  if (!(steps >= 0 && steps <= 9e15 && steps == std::floor(steps)) || wall < 0)
    throw Error(file + ": last row: total_steps " + FormatExact(steps) + " or wall_s " + FormatExact(wall) +
                " is not a count of steps and seconds");
  r->wall_s = wall;
  r->total_steps = static_cast<long long>(steps);
}

std::string F3(double v) { return FormatFixed(v, 3); }

// A table cell's text with its pipes escaped ("avg |dv|" would split the cell).
std::string MarkdownCell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

RunSummary SummarizeRun(const std::string& run_dir, const TableOneBar& bar, const std::string& eval_dir) {
  RunSummary r;
  r.run = run_dir;
  const std::string file = run_dir + "/" + eval_dir + "/results.json";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFile(file));
  } catch (const nlohmann::json::exception& e) {
    throw Error(file + ": not valid JSON: " + e.what());
  }
  if (!j.contains("tracks") || !j["tracks"].is_array() || j["tracks"].empty())
    throw Error(file + ": no 'tracks' array");
  r.min_completion_pct = 1e300;
  for (const auto& t : j["tracks"]) {
    const double max_cte = Num(t, "max_cte", file), pct = Num(t, "completion_pct", file);
    r.avg_cte += Num(t, "avg_cte", file);
    r.avg_max_cte += max_cte;
    r.worst_max_cte = std::max(r.worst_max_cte, max_cte);
    r.avg_abs_dv += Num(t, "avg_abs_dv", file);
    r.avg_max_abs_dv += Num(t, "max_abs_dv", file);
    r.avg_completion_pct += pct;
    r.min_completion_pct = std::min(r.min_completion_pct, pct);
    r.tracks_completed += pct >= 100.0 ? 1 : 0;
    ++r.tracks;
  }
  const double n = r.tracks;
  r.avg_cte /= n;
  r.avg_max_cte /= n;
  r.avg_abs_dv /= n;
  r.avg_max_abs_dv /= n;
  r.avg_completion_pct /= n;
  ReadProgressEnd(run_dir + "/progress.csv", &r);

  if (r.tracks_completed < r.tracks)
    r.bar_failure = std::to_string(r.tracks - r.tracks_completed) + " track(s) not completed";
  else if (r.avg_cte > bar.avg_cte)
    r.bar_failure = "avg cte " + F3(r.avg_cte) + " > " + F3(bar.avg_cte);
  else if (r.worst_max_cte > bar.max_cte_every_track)
    r.bar_failure = "max cte " + F3(r.worst_max_cte) + " > " + F3(bar.max_cte_every_track);
  else if (r.avg_abs_dv > bar.avg_abs_dv)
    r.bar_failure = "avg |dv| " + F3(r.avg_abs_dv) + " > " + F3(bar.avg_abs_dv);
  else if (r.avg_max_abs_dv > bar.avg_max_abs_dv)
    r.bar_failure = "avg max |dv| " + F3(r.avg_max_abs_dv) + " > " + F3(bar.avg_max_abs_dv);
  return r;
}

namespace {

struct Stat {
  double mean = 0, sd = 0;
};
template <typename Get>
Stat Over(const std::vector<RunSummary>& runs, Get get) {
  Stat s;
  for (const RunSummary& r : runs) s.mean += get(r);
  s.mean /= double(runs.size());
  if (runs.size() > 1) {
    for (const RunSummary& r : runs) s.sd += (get(r) - s.mean) * (get(r) - s.mean);
    s.sd = std::sqrt(s.sd / double(runs.size() - 1));
  }
  return s;
}

}  // namespace

std::string SummaryMarkdown(const std::vector<RunSummary>& runs) {
  if (runs.empty()) throw Error("summarize: no runs");
  std::ostringstream o;
  o << "| Run | Completed | Avg cte [m] | Avg max cte [m] | Worst max cte [m] | Avg \\|Δv\\| [m/s] | "
       "Avg max \\|Δv\\| [m/s] | % of path | Train steps | Train wall [min] | Paper's bar |\n";
  o << "|:---|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---|\n";
  for (const RunSummary& r : runs) {
    o << "| " << r.run << " | " << r.tracks_completed << "/" << r.tracks << " | " << F3(r.avg_cte) << " | "
      << F3(r.avg_max_cte) << " | " << F3(r.worst_max_cte) << " | " << F3(r.avg_abs_dv) << " | "
      << F3(r.avg_max_abs_dv) << " | " << FormatFixed(r.avg_completion_pct, 1) << " | " << r.total_steps << " | "
      << FormatFixed(r.wall_s / 60.0, 1) << " | " << (r.bar_failure.empty() ? "met" : "missed: " + MarkdownCell(r.bar_failure))
      << " |\n";
  }
  const auto row = [&](const char* label, bool sd) {
    auto cell = [&](auto get, int digits) {
      const Stat s = Over(runs, get);
      return FormatFixed(sd ? s.sd : s.mean, digits);
    };
    int met = 0;
    for (const RunSummary& r : runs) met += r.bar_failure.empty() ? 1 : 0;
    o << "| **" << label << "** | " << cell([](const RunSummary& r) { return double(r.tracks_completed); }, 1)
      << " | " << cell([](const RunSummary& r) { return r.avg_cte; }, 3) << " | "
      << cell([](const RunSummary& r) { return r.avg_max_cte; }, 3) << " | "
      << cell([](const RunSummary& r) { return r.worst_max_cte; }, 3) << " | "
      << cell([](const RunSummary& r) { return r.avg_abs_dv; }, 3) << " | "
      << cell([](const RunSummary& r) { return r.avg_max_abs_dv; }, 3) << " | "
      << cell([](const RunSummary& r) { return r.avg_completion_pct; }, 1) << " | "
      << cell([](const RunSummary& r) { return double(r.total_steps); }, 0) << " | "
      << cell([](const RunSummary& r) { return r.wall_s / 60.0; }, 1) << " | "
      << (sd ? std::string() : std::to_string(met) + "/" + std::to_string(runs.size()) + " met") << " |\n";
  };
  row("mean", false);
  if (runs.size() > 1) row("std", true);
  return o.str();
}

std::string SummaryJson(const std::vector<RunSummary>& runs) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const RunSummary& r : runs) {
    j.push_back({{"run", r.run},
                 {"tracks", r.tracks},
                 {"tracks_completed", r.tracks_completed},
                 {"avg_cte", r.avg_cte},
                 {"avg_max_cte", r.avg_max_cte},
                 {"worst_max_cte", r.worst_max_cte},
                 {"avg_abs_dv", r.avg_abs_dv},
                 {"avg_max_abs_dv", r.avg_max_abs_dv},
                 {"avg_completion_pct", r.avg_completion_pct},
                 {"min_completion_pct", r.min_completion_pct},
                 {"total_steps", r.total_steps},
                 {"wall_s", r.wall_s},
                 {"meets_paper_bar", r.bar_failure.empty()},
                 {"bar_failure", r.bar_failure}});
  }
  return DumpJson(j, 2) + "\n";
}

// ---- groups ----

namespace {

struct Metric {
  const char* label;  // the table's column
  const char* key;    // in the JSON
  int digits;
  double (*get)(const RunSummary&);
};

const std::vector<Metric>& TableMetrics() {
  static const std::vector<Metric> metrics = {
      {"Completed", "tracks_completed", 1, [](const RunSummary& r) { return double(r.tracks_completed); }},
      {"Avg cte [m]", "avg_cte", 3, [](const RunSummary& r) { return r.avg_cte; }},
      {"Avg max cte [m]", "avg_max_cte", 3, [](const RunSummary& r) { return r.avg_max_cte; }},
      {"Worst max cte [m]", "worst_max_cte", 3, [](const RunSummary& r) { return r.worst_max_cte; }},
      {"Avg |dv| [m/s]", "avg_abs_dv", 3, [](const RunSummary& r) { return r.avg_abs_dv; }},
      {"Avg max |dv| [m/s]", "avg_max_abs_dv", 3, [](const RunSummary& r) { return r.avg_max_abs_dv; }},
      {"% of path", "avg_completion_pct", 1, [](const RunSummary& r) { return r.avg_completion_pct; }},
      {"Train steps", "total_steps", 0, [](const RunSummary& r) { return double(r.total_steps); }},
      {"Train wall [min]", "wall_min", 1, [](const RunSummary& r) { return r.wall_s / 60.0; }},
  };
  return metrics;
}

std::vector<double> Values(const std::vector<RunSummary>& runs, const Metric& m) {
  std::vector<double> v;
  for (const RunSummary& r : runs) v.push_back(m.get(r));
  return v;
}

int BarMet(const std::vector<RunSummary>& runs) {
  int met = 0;
  for (const RunSummary& r : runs) met += r.bar_failure.empty() ? 1 : 0;
  return met;
}

}  // namespace

std::vector<GroupSummary> SummarizeGroups(const std::vector<RunGroup>& groups, const TableOneBar& bar,
                                          const std::string& eval_dir) {
  if (groups.empty()) throw Error("summarize: no runs");
  std::vector<GroupSummary> out;
  for (const RunGroup& g : groups) {
    if (g.run_dirs.empty()) throw Error("summarize: setting " + g.name + " has no runs");
    GroupSummary s;
    s.name = g.name;
    for (std::size_t i = 0; i < g.run_dirs.size(); ++i) {
      RunSummary r = SummarizeRun(g.run_dirs[i], bar, eval_dir);
      if (i < g.labels.size()) r.run = g.labels[i];
      s.runs.push_back(std::move(r));
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::string GroupSummaryMarkdown(const std::vector<GroupSummary>& groups) {
  std::ostringstream o;
  for (const GroupSummary& g : groups) {
    const int n = static_cast<int>(g.runs.size());
    const int met = BarMet(g.runs);
    o << "## " << g.name << " (" << n << (n == 1 ? " run" : " runs") << ")\n\n" << SummaryMarkdown(g.runs);
    std::vector<SeedStats> stats;
    for (const Metric& m : TableMetrics()) stats.push_back(ComputeSeedStats(Values(g.runs, m)));
    auto row = [&](const char* label, auto cell, const std::string& last) {
      o << "| **" << label << "** |";
      for (std::size_t k = 0; k < stats.size(); ++k) o << " " << cell(stats[k], TableMetrics()[k].digits) << " |";
      o << " " << last << " |\n";
    };
    auto interval = [](const Interval& i, int digits) {
      return "[" + FormatFixed(i.lo, digits) + ", " + FormatFixed(i.hi, digits) + "]";
    };
    row("95 % CI of the mean", [&](const SeedStats& s, int d) { return interval(s.mean_ci, d); },
        std::to_string(met) + "/" + std::to_string(n) + " = " + FormatFixed(100.0 * met / n, 0) + " % met");
    row("IQM", [](const SeedStats& s, int d) { return FormatFixed(s.iqm, d); }, "");
    row("95 % CI of the IQM", [&](const SeedStats& s, int d) { return interval(s.iqm_ci, d); }, "");
    o << "\n";
  }
  const BootstrapParams p;
  o << "Mean and std: over the runs (sample standard deviation). 95 % CI: percentile bootstrap, "
    << p.resamples << " resamples of the runs with replacement (pf::Rng seed " << p.seed
    << "). IQM: the mean of the middle half, dropping the floor(n/4) lowest and highest runs "
       "(docs/sweeps.md).\n";
  return o.str();
}

std::string GroupSummaryJson(const std::vector<GroupSummary>& groups) {
  const BootstrapParams p;
  nlohmann::ordered_json j;
  j["bootstrap"] = {{"method", "percentile"}, {"resamples", p.resamples}, {"level", p.level}, {"seed", p.seed}};
  nlohmann::ordered_json settings = nlohmann::ordered_json::array();
  for (const GroupSummary& g : groups) {
    nlohmann::ordered_json s;
    s["setting"] = g.name;
    s["runs"] = nlohmann::ordered_json::parse(SummaryJson(g.runs));
    s["meets_paper_bar"] = BarMet(g.runs);
    nlohmann::ordered_json stats;
    for (const Metric& m : TableMetrics()) {
      const SeedStats st = ComputeSeedStats(Values(g.runs, m));
      stats[m.key] = {{"n", st.n},
                      {"mean", st.mean},
                      {"sd", st.sd},
                      {"mean_ci", {st.mean_ci.lo, st.mean_ci.hi}},
                      {"iqm", st.iqm},
                      {"iqm_ci", {st.iqm_ci.lo, st.iqm_ci.hi}}};
    }
    s["stats"] = stats;
    settings.push_back(s);
  }
  j["settings"] = settings;
  return DumpJson(j, 2) + "\n";
}

namespace {

constexpr int kCurveBlocks = 50;  // points per curve

struct CurveMetric {
  const char* column;  // in progress.csv
  const char* file;
  const char* title;
  const char* y_label;
};

const CurveMetric kCurveMetrics[] = {
    {"completion_pct", "curve_completion.svg", "Training episodes: % of the path completed", "% of path"},
    {"avg_cte", "curve_cte.svg", "Training episodes: average cte", "avg cte [m]"},
    {"avg_abs_dv", "curve_abs_dv.svg", "Training episodes: average |dv|", "avg |dv| [m/s]"},
    {"reward_per_step", "curve_reward.svg", "Training episodes: reward per step", "reward per step"},
};

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

// The mean of v[from, to) ignoring NaN cells; NaN if none.
double BlockMean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0;
  int n = 0;
  for (std::size_t i = from; i < to && i < v.size(); ++i)
    if (std::isfinite(v[i])) s += v[i], ++n;
  return n > 0 ? s / n : std::nan("");
}

}  // namespace

std::vector<std::pair<std::string, std::string>> GroupCurveFigures(const std::vector<RunGroup>& groups) {
  // progress.csv of every run, read once.
  std::vector<std::vector<Csv>> csvs;
  for (const RunGroup& g : groups) {
    csvs.emplace_back();
    for (const std::string& d : g.run_dirs) csvs.back().push_back(ReadCsv(d + "/progress.csv"));
  }
  BootstrapParams band;
  band.resamples = 2000;  // per point; enough for a drawn band
  std::vector<std::pair<std::string, std::string>> out;
  for (const CurveMetric& metric : kCurveMetrics) {
    PlotSpec spec;
    spec.title = std::string(metric.title) + " (mean over runs; thin lines: 95 % bootstrap CI)";
    spec.x_label = "episode";
    spec.y_label = metric.y_label;
    spec.legend_outside = true;
    if (std::string(metric.column) == "completion_pct") spec.y_lo = 0, spec.y_hi = 100;
    for (std::size_t gi = 0; gi < groups.size(); ++gi) {
      std::vector<std::vector<double>> columns;
      std::size_t episodes = SIZE_MAX;
      for (std::size_t ri = 0; ri < csvs[gi].size(); ++ri) {
        const std::string file = groups[gi].run_dirs[ri] + "/progress.csv";
        columns.push_back(csvs[gi][ri].Column(metric.column, file));
        episodes = std::min(episodes, columns.back().size());
      }
      if (columns.empty() || episodes == 0) continue;
      const std::size_t block = std::max<std::size_t>(1, (episodes + kCurveBlocks - 1) / kCurveBlocks);
      const std::string color = kPalette[gi % (sizeof kPalette / sizeof kPalette[0])];
      Series mean{groups[gi].name + " (" + std::to_string(columns.size()) + " runs)", {}, {}, color, 2.0};
      Series lo{"", {}, {}, color, 1.0, 0.45}, hi{"", {}, {}, color, 1.0, 0.45};
      for (std::size_t b = 0; b + block <= episodes; b += block) {
        std::vector<double> per_run;
        for (const std::vector<double>& c : columns) {
          const double m = BlockMean(c, b, b + block);
          if (std::isfinite(m)) per_run.push_back(m);
        }
        if (per_run.empty()) continue;
        const double x = double(b) + 0.5 * double(block);
        const Interval ci = BootstrapCi(per_run, Mean, band);
        mean.x.push_back(x), mean.y.push_back(Mean(per_run));
        lo.x.push_back(x), lo.y.push_back(ci.lo);
        hi.x.push_back(x), hi.y.push_back(ci.hi);
      }
      spec.series.push_back(lo);
      spec.series.push_back(hi);
      spec.series.push_back(mean);
    }
    out.push_back({metric.file, SvgFile(spec)});
  }
  return out;
}

}  // namespace pf
