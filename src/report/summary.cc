#include "report/summary.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/io.h"
#include "report/csv.h"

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
  return j.dump(2) + "\n";
}

}  // namespace pf
