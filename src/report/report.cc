#include "report/report.h"

#include "eval/results_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <type_traits>
#include <utility>
#include <variant>

#include <nlohmann/json.hpp>

#include "agent/policy_file.h"
#include "common/error.h"
#include "common/io.h"
#include "common/csv.h"
#include "common/process.h"
#include "config/config.h"
#include "config/controller_factory.h"
#include "env/env.h"
#include "report/colours.h"
#include "report/html_escape.h"
#include "report/svg_plot.h"
#include "track/path.h"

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
    "pre{background:#f6f6f6;padding:1em;font-size:12px;overflow:auto}"
    "div.verdict{border:2px solid #333;padding:0.6em 1em;margin:1em 0;background:#fafafa}"
    "div.verdict p{margin:0.3em 0}span.pass{color:#1a7f37;font-weight:bold}span.fail{color:#c62828;font-weight:bold}"
    "p.rule{font-size:12px;color:#555}</style>";

// The report's files (figures/NAME.svg), kept in memory until every part
// has been built: a report that fails half-way writes nothing.
struct ReportFiles {
  std::vector<std::pair<std::string, std::string>> files;  // path inside the folder, content
  ControllerColours colours;  // one colour per controller on the whole page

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

// A window around the point of `log` farthest from the path, large enough
// to show the lines apart: the inset of the track figure. `name_it`: the
// label names the controller (a figure of several).
Inset WorstCteWindow(const TrackLog& log, bool name_it) {
  double worst = -1, wx = 0, wy = 0;
  for (std::size_t i = 0; i < log.cte.size() && i < log.x.size() && i < log.y.size(); ++i)
    if (std::isfinite(log.cte[i]) && std::isfinite(log.x[i]) && std::isfinite(log.y[i]) && log.cte[i] > worst)
      worst = log.cte[i], wx = log.x[i], wy = log.y[i];
  Inset in;
  if (worst < 0) return in;
  const double half = std::max(3.0, 4.0 * worst);
  in.x0 = wx - half, in.x1 = wx + half, in.y0 = wy - half, in.y1 = wy + half;
  in.label = "zoom: " + (name_it ? log.name + "'s " : std::string()) + "largest cte, " + F(worst, 3) + " m";
  return in;
}

// The reference path and the driven lines on it (with the zoomed inset on
// the worst spot of logs[focus], the controller under evaluation), then the
// signed cte and the speed error along the path. Each controller has its
// page colour in all three.
std::string TrackFigures(const std::string& title, const std::string& file_prefix, const Csv& ref,
                         const std::string& ref_file, const std::vector<TrackLog>& logs, ReportFiles* out,
                         std::size_t focus = 0) {
  const bool several = logs.size() > 1;
  PlotSpec p;
  p.title = title + ": reference and driven path";
  p.x_label = "x [m]";
  p.y_label = "y [m]";
  p.equal_aspect = true;
  p.height = 460;
  p.series.push_back({"reference", ref.Column("x", ref_file), ref.Column("y", ref_file), kReferenceColour, 1.5, 1.0,
                      true});
  for (const TrackLog& l : logs) p.series.push_back({l.name, l.x, l.y, out->colours.Of(l.name), 1.5});
  if (focus < logs.size()) p.inset = WorstCteWindow(logs[focus], several);
  std::string html = out->Figure(file_prefix + "_path", p);

  PlotSpec c;
  const bool all_signed = std::all_of(logs.begin(), logs.end(), [](const TrackLog& l) { return l.has_signed; });
  c.title = all_signed ? "Signed cross-track error along the path (> 0: left of the path)"
                       : "Cross-track error along the path";
  c.x_label = "distance along the path s [m]";
  c.y_label = all_signed ? "signed cte [m]" : "cte [m]";
  c.legend = several;
  for (const TrackLog& l : logs) c.series.push_back({l.name, l.s, l.signed_cte, out->colours.Of(l.name), 1.5});
  html += out->Figure(file_prefix + "_cte", c);

  PlotSpec d;
  d.title = "Velocity error v - v_ref along the path";
  d.x_label = "distance along the path s [m]";
  d.y_label = "dv [m/s]";
  d.legend = several;
  for (const TrackLog& l : logs) d.series.push_back({l.name, l.s, l.dv, out->colours.Of(l.name), 1.5});
  html += out->Figure(file_prefix + "_dv", d);
  return html;
}

// The path file of an evaluation of one user path (`eval --path FILE`),
// from its provenance; "" otherwise.
std::string SinglePathFileOf(const nlohmann::json& results) {
  if (!results.is_object() || !results.contains("provenance")) return "";
  const nlohmann::json& p = results.at("provenance");
  if (!p.is_object() || !p.contains("path") || !p.at("path").is_object()) return "";
  const nlohmann::json& path = p.at("path");
  return path.contains("file") && path.at("file").is_string() ? path.at("file").get<std::string>() : "";
}

// The name of track k (from 1) in a results.json's "tracks": a user path's
// name (a folder of paths, `--paths`, or the file of `--path`: its stem),
// or "" for a test track.
std::string PathNameOf(const nlohmann::json& results, int k) {
  if (!results.is_object() || !results.contains("tracks") || !results.at("tracks").is_array()) return "";
  const nlohmann::json& tracks = results.at("tracks");
  if (k < 1 || static_cast<std::size_t>(k) > tracks.size()) return "";
  const nlohmann::json& t = tracks[static_cast<std::size_t>(k - 1)];
  if (t.is_object() && t.contains("path") && t.at("path").is_string()) return t.at("path").get<std::string>();
  const std::string file = SinglePathFileOf(results);
  if (file.empty()) return "";
  const std::string stem = std::filesystem::path(file).stem().string();
  return stem.empty() ? file : stem;
}

// Whether a results.json is of the paper's test tracks: test tracks 1..n
// (n <= 10, the tracks of its Table I), no user path. Results without a
// provenance record (older files) count by their seeds.
bool OnPaperTestTracks(const nlohmann::json& results) {
  if (!results.is_object() || !results.contains("tracks") || !results.at("tracks").is_array()) return false;
  const nlohmann::json& tracks = results.at("tracks");
  if (tracks.empty() || tracks.size() > PaperTable1().size() || !PathNameOf(results, 1).empty()) return false;
  if (results.contains("provenance")) {
    const nlohmann::json& p = results.at("provenance");
    if (!p.is_object() || !p.contains("test_tracks") || !p.at("test_tracks").is_object()) return false;
    const nlohmann::json& t = p.at("test_tracks");
    if (!t.contains("first_seed") || t.at("first_seed") != kTestSeedBase) return false;
  }
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const nlohmann::json& t = tracks[i];
    if (!t.is_object() || !t.contains("seed") || !t.at("seed").is_number_unsigned() ||
        t.at("seed").get<std::uint64_t>() != kTestSeedBase + i)
      return false;
  }
  return true;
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

// ---- the verdict ----

// A value against a reference, lower is better: "paper 0.115 ✓".
std::string Against(const std::string& who, double value, double reference, int decimals) {
  const bool pass = value <= reference;
  return HtmlEscape(who) + " " + F(reference, decimals) + " " +
         (pass ? "<span class=\"pass\">✓</span>" : "<span class=\"fail\">✗</span>");
}

// What the verdict compares: the evaluated controller's numbers, and where
// they can be judged, the paper's and the classical controllers'.
struct VerdictInput {
  std::string controller;
  int tracks = 0, completed = 0;
  double avg_cte = 0, avg_dv = 0;
  bool paper = false;             // on the paper's test tracks 1..tracks
  std::string not_paper_reason;   // why not, shown when !paper
  std::vector<ComparisonRow> classical;  // the compare folder's classical controllers (may be empty)
};

// Tracks of a results.json completed (end_reason path_completed).
int CompletedTracksOf(const nlohmann::json& results, const std::string& file) {
  int done = 0;
  for (const nlohmann::json& t : results.at("tracks")) {
    if (t.is_object() && t.contains("end_reason") && t.at("end_reason").is_string())
      done += t.at("end_reason").get<std::string>() == "path_completed";
    else
      done += JsonNumber(t, "completion_pct", file) >= 100.0;
  }
  return done;
}

// The paper's Table I over its tracks 1..n: the published average row for
// all ten, else the mean of the first n rows.
PaperRow PaperOver(int n) {
  if (n >= static_cast<int>(PaperTable1().size())) return PaperTable1Average();
  PaperRow m{0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const PaperRow& r = PaperTable1()[static_cast<std::size_t>(i)];
    m.avg_cte += r.avg_cte / n, m.max_cte += r.max_cte / n, m.avg_dv += r.avg_dv / n, m.max_dv += r.max_dv / n;
    m.pct += r.pct / n;
  }
  return m;
}

// The verdict block at the top of a page: completion, then the average cte
// and |Δv| against the paper's Table I (on its test tracks only) and
// against the best classical controller of the compare folder (each
// metric's best), every mark computed, with the rule stated.
std::string VerdictHtml(const VerdictInput& v) {
  std::string html = "<div class=\"verdict\" id=\"verdict\">\n<p><b>" + HtmlEscape(v.controller) + ": " +
                     std::to_string(v.completed) + "/" + std::to_string(v.tracks) + " tracks completed</b>";
  const PaperRow paper = PaperOver(v.tracks);
  const std::string paper_name =
      v.tracks >= static_cast<int>(PaperTable1().size()) ? "paper" : "paper, its tracks 1–" + std::to_string(v.tracks);
  auto best = [&](auto metric) -> const ComparisonRow* {
    const ComparisonRow* b = nullptr;
    for (const ComparisonRow& r : v.classical)
      if (!b || metric(r) < metric(*b)) b = &r;
    return b;
  };
  auto metric_line = [&](const std::string& what, double value, double paper_value, auto metric, const char* unit) {
    std::string line = "; " + what + " " + F(value, 3) + " " + unit;
    std::vector<std::string> refs;
    if (v.paper) refs.push_back(Against(paper_name, value, paper_value, 3));
    if (const ComparisonRow* b = best(metric))
      refs.push_back(Against("best classical: " + b->controller, value, metric(*b), 3));
    if (!refs.empty()) {
      line += " (";
      for (std::size_t i = 0; i < refs.size(); ++i) line += (i ? "; " : "") + refs[i];
      line += ")";
    }
    return line;
  };
  html += metric_line("avg cte", v.avg_cte, paper.avg_cte, [](const ComparisonRow& r) { return r.average.avg_cte; }, "m");
  html += metric_line("avg |Δv|", v.avg_dv, paper.avg_dv, [](const ComparisonRow& r) { return r.average.avg_abs_dv; },
                      "m/s");
  html += ".</p>\n<p class=\"rule\">✓: at most the reference's value, ✗: above it (lower is better; the values as "
          "shown, to 3 decimals, are compared unrounded).";
  if (v.paper)
    html += " Paper: Table I of Hess &amp; Ljungbergh, " +
            std::string(v.tracks >= static_cast<int>(PaperTable1().size()) ? "its average row"
                                                                           : "the mean of its first " + std::to_string(v.tracks) + " rows") +
            ".";
  else
    html += " No comparison with the paper: " + HtmlEscape(v.not_paper_reason) + ".";
  if (!v.classical.empty())
    html += " Best classical: of the compare folder's classical controllers, the one lowest on that metric.";
  return html + "</p>\n</div>\n";
}

// The verdict's input from an evaluation's results.json.
VerdictInput VerdictOf(const nlohmann::json& results, const std::string& file, const std::string& controller) {
  VerdictInput v;
  v.controller = controller;
  v.tracks = static_cast<int>(results.at("tracks").size());
  v.completed = CompletedTracksOf(results, file);
  v.avg_cte = JsonNumber(results.at("average"), "avg_cte", file);
  v.avg_dv = JsonNumber(results.at("average"), "avg_abs_dv", file);
  v.paper = OnPaperTestTracks(results);
  if (!v.paper)
    v.not_paper_reason = !PathNameOf(results, 1).empty()
                             ? "the run drove user paths, not the paper's test tracks"
                             : v.tracks > static_cast<int>(PaperTable1().size())
                                   ? "more tracks than the paper's ten"
                                   : "the tracks are not the paper's test tracks 1–" + std::to_string(v.tracks);
  return v;
}

// The classical controllers of a comparison's rows (by the registry).
std::vector<ComparisonRow> ClassicalRows(const std::vector<ComparisonRow>& rows, const std::string& except) {
  std::vector<ComparisonRow> out;
  for (const ComparisonRow& r : rows)
    if (IsControllerName(r.controller) && r.controller != except) out.push_back(r);
  return out;
}

// The controller a comparison evaluates: its learned policy (a name the
// registry does not know), else its first controller.
std::size_t EvaluatedRow(const std::vector<ComparisonRow>& rows) {
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (!IsControllerName(rows[i].controller)) return i;
  return 0;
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
  std::size_t focus = 0;
  const std::string evaluated = rows.empty() ? "" : rows[EvaluatedRow(rows)].controller;
  for (const ComparisonRow& row : rows) {
    tracks = row.tracks;
    const int shown = std::clamp(k, 1, std::max(tracks, 1));
    const std::string log_file = dir + "/" + row.controller + "/" + TrackName(shown) + ".csv";
    if (!FileExists(log_file)) continue;
    if (row.controller == evaluated) focus = logs.size();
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
                             "compare_" + TrackName(shown), ReadCsv(ref_file), ref_file, logs, out, focus);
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

std::string Page(const std::string& title, const std::string& body, const std::string& config_html) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" + HtmlEscape(title) + "</title>\n" +
         kStyle + "</head><body>\n" + body + config_html + "</body></html>\n";
}

// A setting's value as the config file writes it.
std::string SettingText(const ConfigField::Ref& ref) {
  return std::visit(
      [](auto* v) -> std::string {
        using T = std::remove_pointer_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) return FormatExact(*v);
        else if constexpr (std::is_same_v<T, bool>) return *v ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>) return "\"" + *v + "\"";
        else return std::to_string(*v);
      },
      ref);
}

// The folder's config.toml: first the settings that differ from the
// defaults (the Config the code starts from), then the whole file, folded.
std::string ConfigHtml(const std::string& dir) {
  const std::string file = dir + "/config.toml";
  if (!FileExists(file)) return "";
  const std::string text = ReadFile(file, kConfigFileLimit);
  std::string html = "<h2>Configuration</h2>\n";
  Config run;
  std::string error;
  try {
    LoadConfigFile(file, &run);
  } catch (const Error& e) {
    error = e.what();
  }
  if (!error.empty()) {
    html += "<p class=\"note\" id=\"config-diff\">The settings cannot be compared with the defaults: " +
            HtmlEscape(error) + "</p>\n";
  } else {
    Config defaults;
    TextTable t;
    t.header = {"setting", "this run", "default"};
    for (const ConfigField& f : ConfigFields()) {
      const std::string mine = SettingText(f.ref(run)), base = SettingText(f.ref(defaults));
      if (mine != base) t.rows.push_back({f.name(), mine, base});
    }
    if (t.rows.empty()) {
      html += "<p id=\"config-diff\">Every setting has its default value.</p>\n";
    } else {
      std::string table = HtmlTable(t);
      table.replace(0, std::string("<table class=\"results\"").size(),
                    "<table class=\"results\" id=\"config-diff\"");
      html += "<p>" + std::to_string(t.rows.size()) + " settings differ from the defaults:</p>\n" + table;
    }
  }
  return html + "<details><summary>The whole configuration (" + HtmlEscape(file) +
         ")</summary>\n<pre id=\"config\">" + HtmlEscape(text) + "</pre>\n</details>\n";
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
    // The policy's colour (as in every figure of the page), faint per episode.
    p.series.push_back({"per episode", ep, y, kPolicyColour, 0.8, 0.3, false, !percent});
    p.series.push_back({"moving average (" + std::to_string(opts.smoothing_window) + ")", ep,
                        MovingAverage(y, opts.smoothing_window), kPolicyColour, 2.0});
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
    p.series.push_back({"", vep, v.Column(c.column, validation_file), kPolicyColour, 2.0});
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
  std::string results_html, track_html, verdict_html;
  const std::string results_file = run + "/eval/results.json";
  std::string compare_dir;
  for (const std::string& d : {run + "/compare", run})
    if (FileExists(d + "/comparison.json")) {
      compare_dir = d;
      break;
    }
  if (FileExists(results_file)) {
    const nlohmann::json results = ReadJson(results_file);
    results_html = TableOneHtml(results, results_file);
    const std::string controller = results.contains("controller") && results.at("controller").is_string()
                                       ? results.at("controller").get<std::string>()
                                       : "policy";
    out->colours.Of(controller);  // the policy's colour first
    VerdictInput v = VerdictOf(results, results_file, controller);
    if (!compare_dir.empty()) {
      const std::string file = compare_dir + "/comparison.json";
      v.classical = ClassicalRows(ParseComparisonRows(ReadFile(file), file), controller);
    }
    verdict_html = VerdictHtml(v);
    const int k = std::min<int>(opts.figure_track, static_cast<int>(results.at("tracks").size()));
    if (k >= 1) track_html = EvalTrackSection(run + "/eval", k, controller, out, PathNameOf(results, k));
  } else {
    results_html = "<p class=\"note\">No evaluation yet: <code>pathfollow eval --policy " + HtmlEscape(run) +
                   "/policy.safetensors --out " + HtmlEscape(run) + "/eval</code> writes it.</p>\n";
  }
  std::string comparison;
  if (!compare_dir.empty()) comparison = ComparisonSection(compare_dir, opts.figure_track, out);
  if (FileExists(run + "/robustness/robustness.json")) comparison += RobustnessSection(run + "/robustness");
  const std::string last_wall = progress.rows.empty() || progress.rows.back().empty() ? "" : progress.rows.back().back();
  const std::string body =
      "<h1>Deep Deterministic Path Following: reproduction report</h1>\n<p>Run <code>" + HtmlEscape(run) + "</code>: " +
      std::to_string(progress.rows.size()) + " training episodes, wall time " + HtmlEscape(last_wall) +
      " s. Paper: Hess &amp; Ljungbergh, arXiv 2104.06014.</p>\n" + verdict_html +
      "<h2>Results on the test tracks (Table I), policy without noise</h2>\n" + results_html + comparison + training +
      track_html;
  return Page("pathfollow report: " + run, body, ConfigHtml(run));
}

std::string EvalPage(const ReportOptions& opts, ReportFiles* out) {
  const std::string& dir = opts.run_dir;
  const std::string results_file = dir + "/results.json";
  const nlohmann::json results = ReadJson(results_file);
  const std::string controller =
      results.contains("controller") && results.at("controller").is_string() ? results.at("controller").get<std::string>()
                                                                             : "controller";
  const std::string table = TableOneHtml(results, results_file);
  out->colours.Of(controller);
  VerdictInput v = VerdictOf(results, results_file, controller);
  // An eval folder inside a compare folder (compare/NAME): the others.
  std::filesystem::path folder = std::filesystem::absolute(dir).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();  // "DIR/"
  const std::string parent = folder.parent_path().string();
  if (!parent.empty() && FileExists(parent + "/comparison.json")) {
    const std::string file = parent + "/comparison.json";
    v.classical = ClassicalRows(ParseComparisonRows(ReadFile(file), file), controller);
  }
  const std::string verdict = VerdictHtml(v);
  const int k = std::min<int>(opts.figure_track, static_cast<int>(results.at("tracks").size()));
  const std::string track = k >= 1 ? EvalTrackSection(dir, k, controller, out, PathNameOf(results, k)) : "";
  std::string provenance;
  if (results.contains("provenance"))
    provenance = "<h2>What was evaluated</h2>\n<pre id=\"provenance\">" + HtmlEscape(results.at("provenance").dump(2)) +
                 "</pre>\n";
  const std::string body = "<h1>Evaluation of " + HtmlEscape(controller) + "</h1>\n<p>Folder <code>" + HtmlEscape(dir) +
                           "</code>.</p>\n" + verdict + "<h2>Results per track (Table I layout)</h2>\n" + table + track +
                           provenance;
  return Page("pathfollow evaluation: " + dir, body, ConfigHtml(dir));
}

// The verdict of a compare folder: on its evaluated controller (its learned
// policy, else its first), against the other classical ones.
std::string CompareVerdict(const std::string& dir, const std::vector<ComparisonRow>& rows) {
  if (rows.empty()) return "";
  const ComparisonRow& e = rows[EvaluatedRow(rows)];
  VerdictInput v;
  v.controller = e.controller;
  v.tracks = e.tracks;
  v.completed = e.completed;
  v.avg_cte = e.average.avg_cte;
  v.avg_dv = e.average.avg_abs_dv;
  v.classical = ClassicalRows(rows, e.controller);
  const std::string results_file = dir + "/" + e.controller + "/results.json";
  if (FileExists(results_file)) {
    const VerdictInput r = VerdictOf(ReadJson(results_file), results_file, e.controller);
    v.paper = r.paper;
    v.not_paper_reason = r.not_paper_reason;
  } else {
    v.not_paper_reason = "the folder holds no " + e.controller + "/results.json saying which tracks were driven";
  }
  return VerdictHtml(v);
}

std::string ComparePage(const ReportOptions& opts, ReportFiles* out) {
  const std::string& dir = opts.run_dir;
  const std::string file = dir + "/comparison.json";
  const std::vector<ComparisonRow> rows = ParseComparisonRows(ReadFile(file), file);
  if (!rows.empty()) out->colours.Of(rows[EvaluatedRow(rows)].controller);
  const std::string body = "<h1>Controllers compared</h1>\n<p>Folder <code>" + HtmlEscape(dir) + "</code>.</p>\n" +
                           CompareVerdict(dir, rows) + ComparisonSection(dir, opts.figure_track, out);
  return Page("pathfollow comparison: " + dir, body, ConfigHtml(dir));
}

// The figures/PREFIX*.svg a study wrote, inlined in file-name order.
std::string InlineFigures(const std::string& dir, const std::string& prefix) {
  std::vector<std::string> figures;
  if (std::filesystem::is_directory(dir + "/figures"))
    for (const auto& e : std::filesystem::directory_iterator(dir + "/figures"))
      if (e.path().filename().string().rfind(prefix, 0) == 0 && e.path().extension() == ".svg")
        figures.push_back(e.path().string());
  std::sort(figures.begin(), figures.end());
  std::string html;
  for (const std::string& f : figures) {
    const std::string svg = ReadFile(f);
    const auto start = svg.find("<svg");
    if (start == std::string::npos) throw Error(f + ": not an SVG file (no <svg element)");
    html += "<figure class=\"fig\">" + svg.substr(start) + "</figure>\n";
  }
  return html;
}

// A study's Markdown as HTML: each run of table lines a table, every other
// non-empty line a paragraph, in their order.
std::string MarkdownBlocks(const std::string& md) {
  std::istringstream in(md);
  std::string html, table;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '|') {
      table += line + "\n";
      continue;
    }
    if (!table.empty()) html += MarkdownTableToHtml(table), table.clear();
    if (!line.empty()) html += "<p>" + HtmlEscape(line) + "</p>\n";
  }
  return table.empty() ? html : html + MarkdownTableToHtml(table);
}

// The column of `name` in a CSV header; pf::Error naming the file if absent.
std::size_t ColumnIndex(const Csv& csv, const std::string& name, const std::string& file) {
  const auto it = std::find(csv.header.begin(), csv.header.end(), name);
  if (it == csv.header.end()) throw Error(file + ": no column '" + name + "'");
  return static_cast<std::size_t>(it - csv.header.begin());
}

// An operating-domain map (`pathfollow domain`): the verdict (each
// controller's cells fully completed, the widest domain first), the table
// of domain.md and the heat maps.
std::string DomainPage(const ReportOptions& opts, ReportFiles* out) {
  const std::string& dir = opts.run_dir;
  const std::string csv_file = dir + "/domain.csv";
  const Csv csv = ReadCsv(csv_file);
  const std::size_t name_col = ColumnIndex(csv, "controller", csv_file);
  const std::vector<double> tracks = csv.Column("tracks", csv_file), completed = csv.Column("completed", csv_file);
  struct Domain {
    std::string name;
    int full = 0, cells = 0, done = 0, tracks = 0;
  };
  std::vector<Domain> domains;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    if (name_col >= csv.rows[i].size()) throw Error(csv_file + ":" + std::to_string(i + 2) + ": no controller");
    const std::string& name = csv.rows[i][name_col];
    auto it = std::find_if(domains.begin(), domains.end(), [&](const Domain& d) { return d.name == name; });
    if (it == domains.end()) it = domains.insert(domains.end(), Domain{name});
    out->colours.Of(name);
    ++it->cells;
    it->full += completed[i] == tracks[i];
    it->done += static_cast<int>(std::lround(completed[i]));
    it->tracks += static_cast<int>(std::lround(tracks[i]));
  }
  if (domains.empty()) throw Error(csv_file + ": no cells");
  std::vector<Domain> ranked = domains;
  std::stable_sort(ranked.begin(), ranked.end(), [](const Domain& a, const Domain& b) { return a.full > b.full; });
  std::string verdict = "<div class=\"verdict\" id=\"verdict\">\n<p><b>Widest domain: " + HtmlEscape(ranked[0].name) +
                        ", " + std::to_string(ranked[0].full) + "/" + std::to_string(ranked[0].cells) +
                        " cells fully completed</b>";
  for (std::size_t i = 1; i < ranked.size(); ++i)
    verdict += "; " + HtmlEscape(ranked[i].name) + " " + std::to_string(ranked[i].full) + "/" +
               std::to_string(ranked[i].cells);
  verdict += ".</p>\n<p class=\"rule\">A cell (a v_avg, a steering range";
  const auto axis = std::find(csv.header.begin(), csv.header.end(), "axis");
  const std::size_t axis_col = static_cast<std::size_t>(axis - csv.header.begin());
  if (axis != csv.header.end() && axis_col < csv.rows[0].size() && !csv.rows[0][axis_col].empty())
    verdict += " and a value of " + HtmlEscape(csv.rows[0][axis_col]);
  verdict += ") is in a controller's domain when it completes every track of the cell; more cells is better.</p>\n";
  for (const Domain& d : domains)
    verdict += "<p>" + HtmlEscape(d.name) + ": " + std::to_string(d.done) + "/" + std::to_string(d.tracks) +
               " tracks completed.</p>\n";
  verdict += "</div>\n";
  const std::string md = ReadFile(dir + "/domain.md");
  const std::string body = "<h1>Operating domain</h1>\n<p>Folder <code>" + HtmlEscape(dir) +
                           "</code>; docs/safety.md explains the map.</p>\n" + verdict + "<h2>Per controller</h2>\n" +
                           MarkdownBlocks(md) + "<h2>Maps</h2>\n" +
                           InlineFigures(dir, "domain_");
  return Page("pathfollow operating domain: " + dir, body, ConfigHtml(dir));
}

// A falsification (`pathfollow falsify`): the verdict (whether the search
// found failures, against random tracks), every episode over the searched
// box, the ranked tracks and the worst track driven.
std::string FalsifyPage(const ReportOptions& opts, ReportFiles* out) {
  const std::string& dir = opts.run_dir;
  const std::string file = dir + "/falsify.json";
  const nlohmann::json j = ReadJson(file);
  auto object = [&](const nlohmann::json& o, const char* key) -> const nlohmann::json& {
    if (!o.is_object() || !o.contains(key) || !o.at(key).is_object())
      throw Error(file + ": expected an object '" + std::string(key) + "'");
    return o.at(key);
  };
  const std::string controller =
      j.is_object() && j.contains("controller") && j.at("controller").is_string() ? j.at("controller").get<std::string>()
                                                                                   : throw Error(file + ": expected a string 'controller'");
  out->colours.Of(controller);
  const nlohmann::json& search = object(j, "search");
  const nlohmann::json& random = object(j, "random_tracks");
  const double failures = JsonNumber(search, "failures", file), episodes = JsonNumber(search, "episodes", file);
  const double random_failures = JsonNumber(random, "failures", file);
  const double random_episodes = JsonNumber(random, "episodes", file);
  const bool pass = failures == 0;
  auto pct = [](double a, double b) { return F(b > 0 ? 100.0 * a / b : 0.0, 2); };
  std::string verdict =
      "<div class=\"verdict\" id=\"verdict\">\n<p><b>" + HtmlEscape(controller) + ": " +
      (pass ? "<span class=\"pass\">✓</span> the search found no failing track"
            : "<span class=\"fail\">✗</span> the search found failing tracks") +
      "</b>: " + F(failures, 0) + " failures in " + F(episodes, 0) + " episodes (" + pct(failures, episodes) +
      " %); random tracks of the configured generator: " + F(random_failures, 0) + " in " + F(random_episodes, 0) +
      " (" + pct(random_failures, random_episodes) + " %). Worst max cte found " +
      F(JsonNumber(search, "worst_max_cte", file), 3) + " m (random tracks " +
      F(JsonNumber(random, "worst_max_cte", file), 3) + " m).</p>\n<p class=\"rule\">✓: no episode of the search ended "
      "before the end of its path; ✗: at least one did (a failure: the episode ended early).</p>\n</div>\n";

  // Every episode over the box: completed and failed, and the ranked ones.
  const std::string episodes_file = dir + "/episodes.csv";
  std::string figures;
  if (FileExists(episodes_file)) {
    const Csv e = ReadCsv(episodes_file);
    const std::vector<double> v = e.Column("v_avg", episodes_file), st = e.Column("steer_req_max_deg", episodes_file);
    const std::vector<double> failed = e.Column("failed", episodes_file);
    Series ok{"completed", {}, {}, "#9e9e9e", 2.0, 0.6}, bad{"failed", {}, {}, "#c62828", 2.5, 0.9};
    ok.dots = bad.dots = true;
    for (std::size_t i = 0; i < v.size(); ++i) {
      Series& s = failed[i] != 0.0 ? bad : ok;
      s.x.push_back(v[i]);
      s.y.push_back(st[i]);
    }
    Series worst{"worst tracks found", {}, {}, "#000000", 3.5, 1.0};
    worst.dots = true;
    if (j.contains("ranked") && j.at("ranked").is_array())
      for (const nlohmann::json& r : j.at("ranked")) {
        worst.x.push_back(JsonNumber(r, "v_avg", file));
        worst.y.push_back(JsonNumber(r, "steer_req_max_deg", file));
      }
    PlotSpec p;
    p.title = "Episodes of the search and the random tracks";
    p.x_label = "v_avg [m/s]";
    p.y_label = "steering range [deg]";
    p.height = 360;
    p.series = {ok, bad, worst};
    figures += out->Figure("falsify_episodes", p);
  }
  // The worst track found, driven.
  const std::string trace = dir + "/tracks/rank_01_trace.csv", path = dir + "/tracks/rank_01_path.csv";
  if (FileExists(trace) && FileExists(path))
    figures += "<h2>The worst track found (rank 1)</h2>\n" +
               TrackFigures("Rank 1", "falsify_rank_01", ReadCsv(path), path, {ReadTrackLog(trace, controller)}, out);
  const std::string md = FileExists(dir + "/falsify.md") ? ReadFile(dir + "/falsify.md") : "";
  const std::string body = "<h1>Falsification of " + HtmlEscape(controller) + "</h1>\n<p>Folder <code>" +
                           HtmlEscape(dir) + "</code>; docs/safety.md explains the search.</p>\n" + verdict +
                           MarkdownBlocks(md) + figures;
  return Page("pathfollow falsification: " + dir, body, ConfigHtml(dir));
}

std::string RobustnessPage(const ReportOptions& opts) {
  const std::string& dir = opts.run_dir;
  const std::string body = "<h1>Robustness study</h1>\n<p>Folder <code>" + HtmlEscape(dir) +
                           "</code>; docs/robustness.md explains the conditions.</p>\n" + RobustnessSection(dir);
  return Page("pathfollow robustness: " + dir, body, ConfigHtml(dir));
}

// pf::Error if `dir` holds files tracked by git (a folder shipped in a
// repository, such as models/default): its report would change the
// repository. Where git is not installed, any folder inside a git work tree
// is refused, as it cannot be told apart.
void RefuseTrackedFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  const std::string abs = fs::absolute(dir).lexically_normal().string();
  if (ToolOnPath("git")) {
    const ToolRun r = RunTool({"git", "-C", abs, "ls-files", "--", "."}, /*keep_output=*/true);
    if (r.status != 0 || r.output.empty()) return;  // not in a work tree, or nothing tracked there
    throw Error(dir + ": holds files tracked by git (e.g. " + r.output.substr(0, r.output.find('\n')) +
                "); pass --out FILE to write the report outside the repository");
  }
  for (fs::path p = abs; !p.empty(); p = p.parent_path()) {
    if (fs::exists(p / ".git"))
      throw Error(dir + ": inside the git work tree " + p.string() +
                  " and git is not installed to tell whether it is tracked; pass --out FILE");
    if (p == p.parent_path()) break;
  }
}

}  // namespace

std::string WriteReport(const ReportOptions& opts) {
  const std::string& dir = opts.run_dir;
  if (opts.out_file.empty()) RefuseTrackedFolder(dir);
  const std::string report = opts.out_file.empty() ? dir + "/report.html" : opts.out_file;
  CheckOutputPath(report);
  const std::string parent = std::filesystem::path(report).parent_path().string();
  const std::string out_dir = parent.empty() ? "." : parent;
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
  else if (FileExists(dir + "/domain.md"))
    html = DomainPage(opts, &out);
  else if (FileExists(dir + "/falsify.json"))
    html = FalsifyPage(opts, &out);
  else if (FileExists(dir + "/results.md") || FileExists(dir + "/track_01.csv") ||
           FileExists(dir + "/comparison.md") || FileExists(dir + "/robustness.md") ||
           FileExists(dir + "/robustness.csv") || FileExists(dir + "/domain.csv") || FileExists(dir + "/falsify.md") ||
           FileExists(dir + "/falsify.csv") || FileExists(dir + "/episodes.csv"))
    // The completion file is written last: without it the command that
    // wrote the folder did not finish (stopped, failed, disk full).
    throw Error(dir + ": incomplete: the command that wrote it did not finish (no results.json, comparison.json, "
                "robustness.json, domain.md or falsify.json); run it again");
  else
    throw Error(dir + ": not an output folder of pathfollow (no progress.csv, results.json, comparison.json, "
                "robustness.json, domain.md or falsify.json)");
  // Everything is built; only now is anything written.
  if (!out.files.empty()) MakeDirs(out_dir + "/figures");
  for (const auto& [name, content] : out.files) WriteFileAtomic(out_dir + "/" + name, content);
  if (!parent.empty()) MakeDirs(parent);
  WriteFileAtomic(report, html);
  return report;
}

}  // namespace pf
