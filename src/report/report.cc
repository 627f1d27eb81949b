#include "report/report.h"

#include "eval/results_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "agent/policy_file.h"
#include "common/error.h"
#include "common/io.h"
#include "common/csv.h"
#include "report/html_escape.h"
#include "report/svg_plot.h"

namespace pf {

namespace {

std::string F(double v, int d) { return FormatFixed(v, d); }

// A table built from data (eval/results_io.h) as HTML.
std::string HtmlTable(const TextTable& t) {
  std::string out = "<table class=\"results\">\n<tr>";
  for (const std::string& c : t.header) out += "<th>" + HtmlEscape(c) + "</th>";
  out += "</tr>\n";
  for (const auto& row : t.rows) {
    out += "<tr>";
    for (const std::string& c : row) out += "<td>" + HtmlEscape(c) + "</td>";
    out += "</tr>\n";
  }
  return out + "</table>\n";
}

// Minimal Markdown table to HTML (for robustness.md).
std::string MarkdownTableToHtml(const std::string& md) {
  std::istringstream in(md);
  std::string line, out = "<table class=\"results\">\n";
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '|') continue;
    if (line.find("---") != std::string::npos) continue;
    std::vector<std::string> cells;
    std::string cur;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
        cur += '|';
        ++i;
      } else if (line[i] == '|') {
        cells.push_back(cur);
        cur.clear();
      } else {
        cur += line[i];
      }
    }
    out += "<tr>";
    for (std::string c : cells) {
      while (!c.empty() && c.front() == ' ') c.erase(c.begin());
      while (!c.empty() && c.back() == ' ') c.pop_back();
      out += (header ? "<th>" : "<td>") + HtmlEscape(c) + (header ? "</th>" : "</td>");
    }
    out += "</tr>\n";
    header = false;
  }
  return out + "</table>\n";
}

const char* kStyle =
    "<style>body{font-family:Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;color:#222}"
    "table.results{border-collapse:collapse;margin:1em 0;font-size:13px}"
    "table.results td,table.results th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
    "tr.avg{font-weight:bold;background:#f3f3f3}figure.fig{margin:0.5em 0}"
    "pre{background:#f6f6f6;padding:1em;font-size:12px;overflow:auto}</style>";

// The report's files (figures/NAME.svg), kept in memory until every part
// has been built: a report that fails half-way writes nothing.
struct ReportFiles {
  std::vector<std::pair<std::string, std::string>> files;  // path inside the folder, content

  // Adds figures/NAME.svg and returns the figure for inlining in the page.
  std::string Figure(const std::string& name, const PlotSpec& p) {
    files.push_back({"figures/" + name + ".svg", SvgFile(p)});
    return "<figure class=\"fig\">" + RenderSvg(p) + "</figure>\n";
  }
};

nlohmann::json ReadJson(const std::string& file) {
  try {
    return nlohmann::json::parse(ReadFile(file));
  } catch (const nlohmann::json::exception& e) {
    throw Error(file + ": not valid JSON (" + std::string(e.what()) + ")");
  }
}

double JsonNumber(const nlohmann::json& j, const char* key, const std::string& file) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_number())
    throw Error(file + ": expected a number '" + std::string(key) + "'");
  return j.at(key).get<double>();
}

std::string TrackName(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "track_%02d", k);
  return name;
}

const char* const kPalette[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2"};

// One driven track log: position, signed cte along the path (|cte| for logs
// written before the signed column existed), speed error.
struct TrackLog {
  std::string name;  // the controller
  std::vector<double> t, x, y, s, cte, signed_cte, dv;
  bool has_signed = false;
};

TrackLog ReadTrackLog(const std::string& file, const std::string& name) {
  const Csv log = ReadCsv(file);
  TrackLog l;
  l.name = name;
  l.t = log.Column("t", file);
  l.x = log.Column("x", file);
  l.y = log.Column("y", file);
  l.s = log.Column("s", file);
  l.cte = log.Column("cte", file);
  l.has_signed = std::find(log.header.begin(), log.header.end(), "signed_cte") != log.header.end();
  l.signed_cte = l.has_signed ? log.Column("signed_cte", file) : l.cte;
  l.dv = log.Column("v", file);
  const std::vector<double> vref = log.Column("v_ref", file);
  for (std::size_t i = 0; i < l.dv.size(); ++i) l.dv[i] -= vref[i];
  return l;
}

// A window around the driven point farthest from the path, large enough to
// show both lines apart: the inset of the track figure.
Inset WorstCteWindow(const std::vector<TrackLog>& logs) {
  double worst = -1, wx = 0, wy = 0;
  for (const TrackLog& l : logs)
    for (std::size_t i = 0; i < l.cte.size() && i < l.x.size(); ++i)
      if (std::isfinite(l.cte[i]) && l.cte[i] > worst) worst = l.cte[i], wx = l.x[i], wy = l.y[i];
  Inset in;
  if (worst < 0) return in;
  const double half = std::max(3.0, 4.0 * worst);
  in.x0 = wx - half, in.x1 = wx + half, in.y0 = wy - half, in.y1 = wy + half;
  in.label = "zoom: largest cte, " + F(worst, 3) + " m";
  return in;
}

// The reference path and the driven lines on it (with the zoomed inset),
// then the signed cte and the speed error along the path.
std::string TrackFigures(const std::string& title, const std::string& file_prefix, const Csv& ref,
                         const std::string& ref_file, const std::vector<TrackLog>& logs, ReportFiles* out) {
  const bool several = logs.size() > 1;
  PlotSpec p;
  p.title = title + ": reference and driven path";
  p.x_label = "x [m]";
  p.y_label = "y [m]";
  p.equal_aspect = true;
  p.height = 460;
  p.series.push_back({"reference", ref.Column("x", ref_file), ref.Column("y", ref_file), "#555555", 1.5, 1.0, true});
  for (std::size_t i = 0; i < logs.size(); ++i)
    p.series.push_back({several ? logs[i].name : "driven", logs[i].x, logs[i].y,
                        several ? kPalette[i % std::size(kPalette)] : "#d62728", 1.5});
  p.inset = WorstCteWindow(logs);
  std::string html = out->Figure(file_prefix + "_path", p);

  PlotSpec c;
  const bool all_signed = std::all_of(logs.begin(), logs.end(), [](const TrackLog& l) { return l.has_signed; });
  c.title = all_signed ? "Signed cross-track error along the path (> 0: left of the path)"
                       : "Cross-track error along the path";
  c.x_label = "distance along the path s [m]";
  c.y_label = all_signed ? "signed cte [m]" : "cte [m]";
  c.legend = several;
  for (std::size_t i = 0; i < logs.size(); ++i)
    c.series.push_back({several ? logs[i].name : "", logs[i].s, logs[i].signed_cte,
                        several ? kPalette[i % std::size(kPalette)] : "#08519c", 1.5});
  html += out->Figure(file_prefix + "_cte", c);

  PlotSpec d;
  d.title = "Velocity error v - v_ref along the path";
  d.x_label = "distance along the path s [m]";
  d.y_label = "dv [m/s]";
  d.legend = several;
  for (std::size_t i = 0; i < logs.size(); ++i)
    d.series.push_back({several ? logs[i].name : "", logs[i].s, logs[i].dv,
                        several ? kPalette[i % std::size(kPalette)] : "#31a354", 1.5});
  html += out->Figure(file_prefix + "_dv", d);
  return html;
}

// The name of track k (from 1) in a results.json's "tracks": a user path's
// name (a folder of paths, `--paths`), or "" for a test track.
std::string PathNameOf(const nlohmann::json& results, int k) {
  if (!results.is_object() || !results.contains("tracks") || !results.at("tracks").is_array()) return "";
  const nlohmann::json& tracks = results.at("tracks");
  if (k < 1 || static_cast<std::size_t>(k) > tracks.size()) return "";
  const nlohmann::json& t = tracks[static_cast<std::size_t>(k - 1)];
  return t.is_object() && t.contains("path") && t.at("path").is_string() ? t.at("path").get<std::string>() : "";
}

// "Test track k", or "Path NAME" for a user path.
std::string TrackTitle(int k, const std::string& path_name) {
  return path_name.empty() ? "Test track " + std::to_string(k) : "Path " + path_name;
}

// Test track k of an evaluation folder, or a note when it holds no logs
// (e.g. models/default/eval, which ships the results only). `path_name`:
// track k is that user path.
std::string EvalTrackSection(const std::string& eval_dir, int k, const std::string& controller, ReportFiles* out,
                             const std::string& path_name = "") {
  const std::string log_file = eval_dir + "/" + TrackName(k) + ".csv";
  const std::string path_file = eval_dir + "/" + TrackName(k) + "_path.csv";
  std::string html = "<h2>" + HtmlEscape(TrackTitle(k, path_name)) + " (Figure 4)</h2>\n";
  if (!FileExists(log_file) || !FileExists(path_file))
    return html + "<p class=\"note\">" + HtmlEscape(eval_dir) + " holds no track logs (" + TrackName(k) +
           ".csv); <code>pathfollow eval --out " + HtmlEscape(eval_dir) + "</code> writes them.</p>\n";
  const Csv ref = ReadCsv(path_file);
  return html + TrackFigures(TrackTitle(k, path_name), TrackName(k), ref, path_file,
                             {ReadTrackLog(log_file, controller)}, out);
}

// Table I (per track and average) beside the paper's; for user paths (a
// folder of paths) one row per path, named, and no paper columns.
std::string TableOneHtml(const nlohmann::json& results, const std::string& file) {
  if (!results.is_object() || !results.contains("tracks") || !results.at("tracks").is_array() ||
      !results.contains("average"))
    throw Error(file + ": expected 'tracks' and 'average'");
  const auto& tracks = results.at("tracks");
  auto cells = [&](const nlohmann::json& t) {
    return "<td>" + F(JsonNumber(t, "avg_cte", file), 3) + "</td><td>" + F(JsonNumber(t, "max_cte", file), 3) +
           "</td><td>" + F(JsonNumber(t, "avg_abs_dv", file), 3) + "</td><td>" +
           F(JsonNumber(t, "max_abs_dv", file), 3) + "</td><td>" + F(JsonNumber(t, "completion_pct", file), 1) +
           "</td>";
  };
  const std::string headers =
      "<th>Avg cte [m]</th><th>Max cte [m]</th><th>Avg |Δv| [m/s]</th><th>Max |Δv| [m/s]</th><th>% of path</th>";
  if (!PathNameOf(results, 1).empty()) {
    std::string table = "<table class=\"results\" id=\"table1\">\n<tr><th>Path</th>" + headers + "</tr>\n";
    for (std::size_t i = 0; i < tracks.size(); ++i)
      table += "<tr><td>" + HtmlEscape(PathNameOf(results, static_cast<int>(i + 1))) + "</td>" + cells(tracks[i]) +
               "</tr>\n";
    return table + "<tr class=\"avg\"><td>Avg</td>" + cells(results.at("average")) + "</tr>\n</table>\n";
  }
  std::string table =
      "<table class=\"results\" id=\"table1\">\n<tr><th rowspan=\"2\">Track</th><th colspan=\"5\">pathfollow</th>"
      "<th colspan=\"5\">paper (Table I)</th></tr>\n<tr>";
  table += headers + headers + "</tr>\n";
  const auto& paper = PaperTable1();
  auto paper_cells = [](const PaperRow& r) {
    return "<td>" + F(r.avg_cte, 3) + "</td><td>" + F(r.max_cte, 3) + "</td><td>" + F(r.avg_dv, 3) + "</td><td>" +
           F(r.max_dv, 3) + "</td><td>" + F(r.pct, 1) + "</td>";
  };
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    table += "<tr><td>" + std::to_string(i + 1) + "</td>" + cells(tracks[i]);
    table += i < paper.size() ? paper_cells(paper[i]) : "<td colspan=\"5\"></td>";
    table += "</tr>\n";
  }
  table += "<tr class=\"avg\"><td>Avg</td>" + cells(results.at("average")) + paper_cells(PaperTable1Average()) +
           "</tr>\n</table>\n";
  return table;
}

// For a compare folder over user paths (`--paths`): one row per path, a
// column per controller (average cte and % of the path from its
// results.json), and the controllers' averages. "" for test tracks.
std::string PerPathComparison(const std::string& dir, const std::vector<ComparisonRow>& rows,
                              std::vector<std::string>* path_names) {
  std::vector<nlohmann::json> results;
  for (const ComparisonRow& row : rows) {
    const std::string file = dir + "/" + row.controller + "/results.json";
    if (!FileExists(file)) return "";
    results.push_back(ReadJson(file));
    if (PathNameOf(results.back(), 1).empty()) return "";
  }
  if (results.empty()) return "";
  const std::string first = dir + "/" + rows[0].controller + "/results.json";
  const std::size_t n = results[0].at("tracks").size();
  for (std::size_t i = 0; i < n; ++i) path_names->push_back(PathNameOf(results[0], static_cast<int>(i + 1)));
  TextTable t;
  t.header = {"Path"};
  for (const ComparisonRow& row : rows) t.header.push_back(row.controller + ": avg cte [m] · % of path");
  auto cell = [](const nlohmann::json& m, const std::string& file) {
    return F(JsonNumber(m, "avg_cte", file), 3) + " · " + F(JsonNumber(m, "completion_pct", file), 1);
  };
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::string> cells = {(*path_names)[i]};
    for (std::size_t c = 0; c < rows.size(); ++c) {
      const std::string file = dir + "/" + rows[c].controller + "/results.json";
      if (results[c].at("tracks").size() != n || PathNameOf(results[c], static_cast<int>(i + 1)) != (*path_names)[i])
        throw Error(file + ": its paths are not those of " + first);
      cells.push_back(cell(results[c].at("tracks")[i], file));
    }
    t.rows.push_back(std::move(cells));
  }
  std::vector<std::string> avg = {"Avg"};
  for (std::size_t c = 0; c < rows.size(); ++c) {
    const std::string file = dir + "/" + rows[c].controller + "/results.json";
    if (!results[c].contains("average")) throw Error(file + ": expected 'average'");
    avg.push_back(cell(results[c].at("average"), file));
  }
  t.rows.push_back(std::move(avg));
  return "<h3>Per path</h3>\n" + HtmlTable(t);
}

// A compare folder (from `pathfollow compare`): the table, and every
// controller on track k with its cte along the path, if the folder holds
// the controllers' track logs; over user paths also the table per path.
std::string ComparisonSection(const std::string& dir, int k, ReportFiles* out) {
  std::string html = "<h2>Comparison of the controllers on the same tracks</h2>\n";
  if (!FileExists(dir + "/comparison.json")) return html;
  const std::string file = dir + "/comparison.json";
  const std::vector<ComparisonRow> rows = ParseComparisonRows(ReadFile(file), file);
  html += HtmlTable(ComparisonTable(rows));
  std::vector<std::string> path_names;
  html += PerPathComparison(dir, rows, &path_names);
  std::vector<TrackLog> logs;
  std::string ref_file;
  int tracks = 0;
  for (const ComparisonRow& row : rows) {
    tracks = row.tracks;
    const int shown = std::clamp(k, 1, std::max(tracks, 1));
    const std::string log_file = dir + "/" + row.controller + "/" + TrackName(shown) + ".csv";
    if (!FileExists(log_file)) continue;
    logs.push_back(ReadTrackLog(log_file, row.controller));
    ref_file = dir + "/" + row.controller + "/" + TrackName(shown) + "_path.csv";
  }
  if (logs.empty() || !FileExists(ref_file)) return html;
  const int shown = std::clamp(k, 1, std::max(tracks, 1));
  const std::string title = static_cast<std::size_t>(shown) <= path_names.size()
                                ? "Path " + path_names[static_cast<std::size_t>(shown - 1)]
                                : "Track " + std::to_string(shown);
  html += "<h3>All controllers on " + HtmlEscape(path_names.empty() ? "track " + std::to_string(shown) : title) +
          "</h3>\n";
  return html + TrackFigures(title + ", all controllers",
                             "compare_" + TrackName(shown), ReadCsv(ref_file), ref_file, logs, out);
}

// For a robustness study over user paths (`--paths`): one row per path, a
// column per controller: in how many conditions it completed the path and
// its average cte there, mean over the conditions; then the same over all
// paths. "" for test tracks.
std::string PerPathRobustness(const std::string& file) {
  const nlohmann::json j = ReadJson(file);
  if (!j.is_object() || !j.contains("paths")) return "";
  auto array = [&](const nlohmann::json& o, const char* key) -> const nlohmann::json& {
    if (!o.is_object() || !o.contains(key) || !o.at(key).is_array())
      throw Error(file + ": expected an array '" + std::string(key) + "'");
    return o.at(key);
  };
  const nlohmann::json& paths = array(j, "paths");
  const nlohmann::json& controllers = array(j, "controllers");
  const nlohmann::json& results = array(j, "results");
  const std::size_t np = paths.size(), ne = controllers.size();
  std::map<std::string, std::size_t> column;
  for (std::size_t e = 0; e < ne; ++e) column[controllers[e].is_string() ? controllers[e].get<std::string>() : ""] = e;
  // completed[p][e], cte_sum[p][e] and the number of conditions of each.
  std::vector<std::vector<int>> completed(np, std::vector<int>(ne, 0)), runs(np, std::vector<int>(ne, 0));
  std::vector<std::vector<double>> cte_sum(np, std::vector<double>(ne, 0.0));
  for (const nlohmann::json& row : results) {
    const auto it = row.is_object() && row.contains("controller") && row.at("controller").is_string()
                        ? column.find(row.at("controller").get<std::string>())
                        : column.end();
    if (it == column.end()) throw Error(file + ": a result names no controller of 'controllers'");
    const nlohmann::json& tracks = array(row, "tracks");
    if (tracks.size() != np) throw Error(file + ": a result has " + std::to_string(tracks.size()) +
                                         " tracks, expected one per path (" + std::to_string(np) + ")");
    for (std::size_t p = 0; p < np; ++p) {
      const nlohmann::json& t = tracks[p];
      if (!t.is_object() || !t.contains("path") || t.at("path") != paths[p])
        throw Error(file + ": track " + std::to_string(p + 1) + " of a result is not path " + paths[p].dump());
      completed[p][it->second] += t.contains("completed") && t.at("completed") == true;
      cte_sum[p][it->second] += JsonNumber(t, "avg_cte", file);
      ++runs[p][it->second];
    }
  }
  TextTable t;
  t.header = {"Path"};
  for (const nlohmann::json& c : controllers) t.header.push_back(c.is_string() ? c.get<std::string>() : "");
  std::vector<int> all_completed(ne, 0), all_runs(ne, 0);
  std::vector<double> all_cte(ne, 0.0);
  for (std::size_t p = 0; p < np; ++p) {
    t.rows.push_back({paths[p].is_string() ? paths[p].get<std::string>() : paths[p].dump()});
    for (std::size_t e = 0; e < ne; ++e) {
      const double mean = runs[p][e] > 0 ? cte_sum[p][e] / runs[p][e] : 0.0;
      t.rows.back().push_back(std::to_string(completed[p][e]) + "/" + std::to_string(runs[p][e]) + " · " + F(mean, 3));
      all_completed[e] += completed[p][e];
      all_runs[e] += runs[p][e];
      all_cte[e] += mean;
    }
  }
  t.rows.push_back({"Avg"});
  for (std::size_t e = 0; e < ne; ++e)
    t.rows.back().push_back(std::to_string(all_completed[e]) + "/" + std::to_string(all_runs[e]) + " · " +
                            F(np > 0 ? all_cte[e] / static_cast<double>(np) : 0.0, 3));
  return "<h3>Per path: conditions completed · average cte [m] over the conditions</h3>\n" + HtmlTable(t);
}

// The robustness study in `dir` (from `pathfollow robustness`): its table
// and its figures, inlined; over user paths also the table per path.
std::string RobustnessSection(const std::string& dir) {
  std::string md = ReadFile(dir + "/robustness.md");
  std::string plain;
  for (std::size_t i = 0; i < md.size(); ++i)
    if (!(md[i] == '*' && i + 1 < md.size() && md[i + 1] == '*')) plain += md[i]; else ++i;
  std::string html = "<h2>Robustness: tracks completed · average cte [m] per condition</h2>\n<p>" +
                     HtmlEscape(plain.substr(0, plain.find('\n'))) + "</p>\n" + MarkdownTableToHtml(plain);
  if (FileExists(dir + "/robustness.json")) html += PerPathRobustness(dir + "/robustness.json");
  std::vector<std::string> figures;
  if (std::filesystem::is_directory(dir + "/figures"))
    for (const auto& e : std::filesystem::directory_iterator(dir + "/figures"))
      if (e.path().filename().string().rfind("robustness_", 0) == 0 && e.path().extension() == ".svg")
        figures.push_back(e.path().string());
  std::sort(figures.begin(), figures.end());
  for (const std::string& f : figures) {
    std::string svg = ReadFile(f);
    const auto start = svg.find("<svg");
    if (start != std::string::npos) html += "<figure class=\"fig\">" + svg.substr(start) + "</figure>\n";
  }
  return html;
}

std::string Page(const std::string& title, const std::string& body, const std::string& config) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" + HtmlEscape(title) + "</title>\n" +
         kStyle + "</head><body>\n" + body +
         (config.empty() ? "" : "<h2>Configuration</h2>\n<pre id=\"config\">" + HtmlEscape(config) + "</pre>\n") +
         "</body></html>\n";
}

std::string ConfigOf(const std::string& dir) {
  return FileExists(dir + "/config.toml") ? ReadFile(dir + "/config.toml") : "";
}

// Figure 3 and the validation curves of a training run.
std::string TrainingSections(const std::string& run, const ReportOptions& opts, const Csv& progress,
                             const std::string& progress_file, ReportFiles* out) {
  const std::vector<double> ep = progress.Column("episode", progress_file);
  const auto phase_at = std::find(progress.header.begin(), progress.header.end(), "phase");
  double explore_end = -1;
  if (phase_at != progress.header.end()) {
    const std::size_t c = static_cast<std::size_t>(phase_at - progress.header.begin());
    for (std::size_t i = 0; i < progress.rows.size(); ++i)
      if (c < progress.rows[i].size() && progress.rows[i][c] != "uniform") {
        explore_end = ep[i];
        break;
      }
  }
  struct Curve {
    const char* column;
    const char* title;
    const char* y;
    const char* file;
  };
  const Curve curves[] = {
      {"cte_per_m", "Cross-track error per metre travelled", "sum cte / distance", "training_cte_per_m"},
      {"abs_dv_per_m", "Velocity error per metre travelled", "sum |dv| / distance [1/s]", "training_dv_per_m"},
      {"reward_per_step", "Average reward per step", "reward / step", "training_reward_per_step"},
      {"completion_pct", "Completed part of the path", "% of path", "training_completion"},
  };
  std::string html = "<h2>Training (Figure 3)</h2>\n";
  for (const Curve& c : curves) {
    const std::vector<double> y = progress.Column(c.column, progress_file);
    PlotSpec p;
    p.title = c.title;
    p.x_label = "episode";
    p.y_label = c.y;
    const bool percent = std::string(c.column) == "completion_pct";
    // Per-episode spikes may leave the plot (2nd..98th percentile), so the
    // moving average is not squeezed flat; the completion has its own scale.
    p.series.push_back({"per episode", ep, y, "#9ecae1", 0.8, 0.6, false, !percent});
    p.series.push_back({"moving average (" + std::to_string(opts.smoothing_window) + ")", ep,
                        MovingAverage(y, opts.smoothing_window), "#08519c", 2.0});
    if (percent) p.y_lo = 0, p.y_hi = 100;
    if (explore_end >= 0) p.markers.push_back({explore_end, "end of uniform exploration"});
    html += out->Figure(c.file, p);
  }

  std::string selection;
  if (FileExists(run + "/policy.safetensors")) {
    const TensorFile policy = LoadTensorFile(run + "/policy.safetensors");
    const auto it = policy.metadata.find("selection");
    if (it != policy.metadata.end()) selection = it->second;
  }
  const std::string validation_file = run + "/validation.csv";
  if (!FileExists(validation_file)) return html;
  const Csv v = ReadCsv(validation_file);
  const std::vector<double> vep = v.Column("episode", validation_file);
  const std::vector<double> best = v.Column("best", validation_file);
  const std::vector<double> n_tracks = v.Column("tracks", validation_file);
  const std::string tracks = n_tracks.empty() ? "0" : std::to_string(std::lround(n_tracks.front()));
  double selected = -1;
  for (std::size_t i = 0; i < vep.size(); ++i)
    if (best[i] == 1.0) selected = vep[i];
  const Curve vcurves[] = {
      {"reward_per_step", "Validation: average reward per step", "reward / step", "validation_reward"},
      {"avg_abs_dv", "Validation: average |dv|", "avg |dv| [m/s]", "validation_abs_dv"},
      {"avg_cte", "Validation: average cte", "avg cte [m]", "validation_cte"},
  };
  html += "<h2>Validation during training</h2>\n";
  for (const Curve& c : vcurves) {
    PlotSpec p;
    // One series: its description goes into the title, not a legend.
    p.title = std::string(c.title) + " (no noise, mean over " + tracks + " tracks)";
    p.x_label = "episode";
    p.y_label = c.y;
    p.legend = false;
    p.series.push_back({"", vep, v.Column(c.column, validation_file), "#08519c", 2.0});
    if (selection.rfind("best", 0) == 0 && selected >= 0) p.markers.push_back({selected, "selected policy"});
    html += out->Figure(c.file, p);
  }
  return (selection.empty() ? "" : "<p id=\"selection\">Policy: " + HtmlEscape(selection) + ".</p>\n") + html;
}

std::string TrainingRunPage(const ReportOptions& opts, ReportFiles* out) {
  const std::string& run = opts.run_dir;
  const std::string progress_file = run + "/progress.csv";
  const Csv progress = ReadCsv(progress_file);
  const std::string training = TrainingSections(run, opts, progress, progress_file, out);
  std::string results_html, track_html;
  const std::string results_file = run + "/eval/results.json";
  if (FileExists(results_file)) {
    const nlohmann::json results = ReadJson(results_file);
    results_html = TableOneHtml(results, results_file);
    const int k = std::min<int>(opts.figure_track, static_cast<int>(results.at("tracks").size()));
    if (k >= 1) track_html = EvalTrackSection(run + "/eval", k, "ddpg", out);
  } else {
    results_html = "<p class=\"note\">No evaluation yet: <code>pathfollow eval --policy " + HtmlEscape(run) +
                   "/policy.safetensors --out " + HtmlEscape(run) + "/eval</code> writes it.</p>\n";
  }
  std::string comparison;
  for (const std::string& d : {run + "/compare", run})
    if (FileExists(d + "/comparison.json")) {
      comparison = ComparisonSection(d, opts.figure_track, out);
      break;
    }
  if (FileExists(run + "/robustness/robustness.json")) comparison += RobustnessSection(run + "/robustness");
  const std::string last_wall = progress.rows.empty() || progress.rows.back().empty() ? "" : progress.rows.back().back();
  const std::string body =
      "<h1>Deep Deterministic Path Following: reproduction report</h1>\n<p>Run <code>" + HtmlEscape(run) + "</code>: " +
      std::to_string(progress.rows.size()) + " training episodes, wall time " + HtmlEscape(last_wall) +
      " s. Paper: Hess &amp; Ljungbergh, arXiv 2104.06014.</p>\n"
      "<h2>Results on the test tracks (Table I), policy without noise</h2>\n" + results_html + comparison + training +
      track_html;
  return Page("pathfollow report: " + run, body, ConfigOf(run));
}

std::string EvalPage(const ReportOptions& opts, ReportFiles* out) {
  const std::string& dir = opts.run_dir;
  const std::string results_file = dir + "/results.json";
  const nlohmann::json results = ReadJson(results_file);
  const std::string controller =
      results.contains("controller") && results.at("controller").is_string() ? results.at("controller").get<std::string>()
                                                                             : "controller";
  const std::string table = TableOneHtml(results, results_file);
  const int k = std::min<int>(opts.figure_track, static_cast<int>(results.at("tracks").size()));
  const std::string track = k >= 1 ? EvalTrackSection(dir, k, controller, out, PathNameOf(results, k)) : "";
  std::string provenance;
  if (results.contains("provenance"))
    provenance = "<h2>What was evaluated</h2>\n<pre id=\"provenance\">" + HtmlEscape(results.at("provenance").dump(2)) +
                 "</pre>\n";
  const std::string body = "<h1>Evaluation of " + HtmlEscape(controller) + "</h1>\n<p>Folder <code>" + HtmlEscape(dir) +
                           "</code>.</p>\n<h2>Results per track (Table I layout)</h2>\n" + table + track + provenance;
  return Page("pathfollow evaluation: " + dir, body, ConfigOf(dir));
}

std::string ComparePage(const ReportOptions& opts, ReportFiles* out) {
  const std::string& dir = opts.run_dir;
  const std::string body = "<h1>Controllers compared</h1>\n<p>Folder <code>" + HtmlEscape(dir) + "</code>.</p>\n" +
                           ComparisonSection(dir, opts.figure_track, out);
  return Page("pathfollow comparison: " + dir, body, ConfigOf(dir));
}

std::string RobustnessPage(const ReportOptions& opts) {
  const std::string& dir = opts.run_dir;
  const std::string body = "<h1>Robustness study</h1>\n<p>Folder <code>" + HtmlEscape(dir) +
                           "</code>; docs/robustness.md explains the conditions.</p>\n" + RobustnessSection(dir);
  return Page("pathfollow robustness: " + dir, body, ConfigOf(dir));
}

}  // namespace

std::string WriteReport(const ReportOptions& opts) {
  const std::string& dir = opts.run_dir;
  ReportFiles out;
  std::string html;
  if (FileExists(dir + "/progress.csv"))
    html = TrainingRunPage(opts, &out);
  else if (FileExists(dir + "/results.json"))
    html = EvalPage(opts, &out);
  else if (FileExists(dir + "/comparison.json"))
    html = ComparePage(opts, &out);
  else if (FileExists(dir + "/robustness.json"))
    html = RobustnessPage(opts);
  else if (FileExists(dir + "/results.md") || FileExists(dir + "/track_01.csv") ||
           FileExists(dir + "/comparison.md") || FileExists(dir + "/robustness.md") ||
           FileExists(dir + "/robustness.csv"))
    // The result JSON is written last: without it the command that wrote
    // the folder did not finish (stopped, failed, disk full).
    throw Error(dir + ": incomplete: the command that wrote it did not finish (no results.json, comparison.json "
                "or robustness.json); run it again");
  else
    throw Error(dir + ": not an output folder of pathfollow (no progress.csv, results.json, comparison.json or "
                "robustness.json)");
  // Everything is built; only now is the folder touched.
  if (!out.files.empty()) MakeDirs(dir + "/figures");
  for (const auto& [name, content] : out.files) WriteFileAtomic(dir + "/" + name, content);
  const std::string report = dir + "/report.html";
  WriteFileAtomic(report, html);
  return report;
}

}  // namespace pf
