#include "report/report.h"

#include <algorithm>
#include <filesystem>

#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "agent/policy_file.h"
#include "common/error.h"
#include "common/io.h"
#include "report/csv.h"
#include "report/svg_plot.h"

namespace pf {

namespace {

std::string Esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

std::string F(double v, int d) { return FormatFixed(v, d); }

// Minimal Markdown table to HTML (for comparison.md).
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
      out += (header ? "<th>" : "<td>") + Esc(c) + (header ? "</th>" : "</td>");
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

// The robustness study in `dir` (from `pathfollow robustness`): its table
// and its figures, inlined.
std::string RobustnessSection(const std::string& dir) {
  std::string md = ReadFile(dir + "/robustness.md");
  std::string plain;
  for (std::size_t i = 0; i < md.size(); ++i)
    if (!(md[i] == '*' && i + 1 < md.size() && md[i + 1] == '*')) plain += md[i]; else ++i;
  std::string html = "<h2>Robustness: tracks completed · average cte [m] per condition</h2>\n<p>" +
                     Esc(plain.substr(0, plain.find('\n'))) + "</p>\n" + MarkdownTableToHtml(plain);
  std::vector<std::string> figures;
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

// report.html of a folder that holds only a robustness study.
std::string WriteRobustnessReport(const std::string& dir) {
  const std::string config = FileExists(dir + "/config.toml") ? ReadFile(dir + "/config.toml") : "";
  const std::string html = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>pathfollow "
                           "robustness: " + Esc(dir) + "</title>\n" + kStyle + "</head><body>\n<h1>Robustness study</h1>\n"
                           "<p>Folder <code>" + Esc(dir) + "</code>; docs/robustness.md explains the conditions.</p>\n" +
                           RobustnessSection(dir) + "<h2>Base configuration</h2>\n<pre id=\"config\">" + Esc(config) +
                           "</pre>\n</body></html>\n";
  const std::string out = dir + "/report.html";
  WriteFileAtomic(out, html);
  return out;
}

}  // namespace

std::string WriteReport(const ReportOptions& opts) {
  const std::string& run = opts.run_dir;
  if (!FileExists(run + "/progress.csv") && FileExists(run + "/robustness.json")) return WriteRobustnessReport(run);
  const std::string progress_file = run + "/progress.csv";
  const std::string results_file = run + "/eval/results.json";
  const Csv progress = ReadCsv(progress_file);
  nlohmann::json results;
  try {
    results = nlohmann::json::parse(ReadFile(results_file));
  } catch (const nlohmann::json::exception& e) {
    throw Error(results_file + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  const std::string config = FileExists(run + "/config.toml") ? ReadFile(run + "/config.toml") : "";
  MakeDirs(run + "/figures");

  // --- Figure 3: training curves -------------------------------------------
  const std::vector<double> ep = progress.Column("episode", progress_file);
  const std::vector<std::string> phase_col = [&] {
    std::vector<std::string> v;
    std::size_t c = 0;
    while (c < progress.header.size() && progress.header[c] != "phase") ++c;
    for (const auto& r : progress.rows) v.push_back(c < r.size() ? r[c] : "");
    return v;
  }();
  double explore_end = -1;
  for (std::size_t i = 0; i < phase_col.size(); ++i)
    if (phase_col[i] != "uniform") {
      explore_end = ep[i];
      break;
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
  std::string figures_html;
  for (const Curve& c : curves) {
    const std::vector<double> y = progress.Column(c.column, progress_file);
    PlotSpec p;
    p.title = c.title;
    p.x_label = "episode";
    p.y_label = c.y;
    p.series.push_back({"per episode", ep, y, "#9ecae1", 0.8, 0.6});
    p.series.push_back({"moving average (" + std::to_string(opts.smoothing_window) + ")", ep,
                        MovingAverage(y, opts.smoothing_window), "#08519c", 2.0});
    if (explore_end >= 0) p.markers.push_back({explore_end, "end of uniform exploration"});
    WriteFileAtomic(run + "/figures/" + c.file + ".svg", SvgFile(p));
    figures_html += "<figure class=\"fig\">" + RenderSvg(p) + "</figure>\n";
  }

  // --- validation of the noise-free policy, and which weights were kept ----
  std::string selection;
  if (FileExists(run + "/policy.safetensors")) {
    const TensorFile policy = LoadTensorFile(run + "/policy.safetensors");
    const auto it = policy.metadata.find("selection");
    if (it != policy.metadata.end()) selection = it->second;
  }
  std::string validation_html;
  const std::string validation_file = run + "/validation.csv";
  if (FileExists(validation_file)) {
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
    for (const Curve& c : vcurves) {
      PlotSpec p;
      // One series: its description goes into the title, not a legend box over the curve.
      p.title = std::string(c.title) + " (no noise, mean over " + tracks + " tracks)";
      p.x_label = "episode";
      p.y_label = c.y;
      p.legend = false;
      p.series.push_back({"", vep, v.Column(c.column, validation_file), "#08519c", 2.0});
      if (selection.rfind("best", 0) == 0 && selected >= 0) p.markers.push_back({selected, "selected policy"});
      WriteFileAtomic(run + "/figures/" + c.file + ".svg", SvgFile(p));
      validation_html += "<figure class=\"fig\">" + RenderSvg(p) + "</figure>\n";
    }
  }
  const std::string selection_html =
      selection.empty() ? "" : "<p id=\"selection\">Policy: " + Esc(selection) + ".</p>\n";

  // --- Figure 4: one test track --------------------------------------------
  const auto& tracks = results.at("tracks");
  int k = std::min<int>(opts.figure_track, static_cast<int>(tracks.size()));
  if (k < 1) throw Error(results_file + ": no tracks");
  char name[32];
  std::snprintf(name, sizeof name, "track_%02d", k);
  const std::string track_file = run + "/eval/" + name + ".csv";
  const std::string path_file = run + "/eval/" + name + "_path.csv";
  const Csv log = ReadCsv(track_file), ref = ReadCsv(path_file);
  std::string track_html;
  {
    PlotSpec p;
    p.title = std::string("Test track ") + std::to_string(k) + ": reference and driven path";
    p.x_label = "x [m]";
    p.y_label = "y [m]";
    p.equal_aspect = true;
    p.height = 420;
    p.series.push_back({"reference", ref.Column("x", path_file), ref.Column("y", path_file), "#555555", 1.5, 1.0, true});
    p.series.push_back({"driven", log.Column("x", track_file), log.Column("y", track_file), "#d62728", 1.5});
    WriteFileAtomic(run + "/figures/" + name + "_path.svg", SvgFile(p));
    track_html += "<figure class=\"fig\">" + RenderSvg(p) + "</figure>\n";
    const std::vector<double> t = log.Column("t", track_file);
    PlotSpec c;
    c.title = "Cross-track error";
    c.x_label = "time [s]";
    c.y_label = "cte [m]";
    c.series.push_back({"", t, log.Column("cte", track_file), "#08519c", 1.5});
    WriteFileAtomic(run + "/figures/" + name + "_cte.svg", SvgFile(c));
    track_html += "<figure class=\"fig\">" + RenderSvg(c) + "</figure>\n";
    std::vector<double> dv = log.Column("v", track_file);
    const std::vector<double> vref = log.Column("v_ref", track_file);
    for (std::size_t i = 0; i < dv.size(); ++i) dv[i] -= vref[i];
    PlotSpec d;
    d.title = "Velocity error v - v_ref";
    d.x_label = "time [s]";
    d.y_label = "dv [m/s]";
    d.series.push_back({"", t, dv, "#31a354", 1.5});
    WriteFileAtomic(run + "/figures/" + name + "_dv.svg", SvgFile(d));
    track_html += "<figure class=\"fig\">" + RenderSvg(d) + "</figure>\n";
  }

  // --- Table I next to the paper's -----------------------------------------
  std::string table =
      "<table class=\"results\" id=\"table1\">\n<tr><th rowspan=\"2\">Track</th><th colspan=\"5\">pathfollow</th>"
      "<th colspan=\"5\">paper (Table I)</th></tr>\n<tr><th>Avg cte</th><th>Max cte</th><th>Avg |Δv|</th>"
      "<th>Max |Δv|</th><th>% of path</th><th>Avg cte</th><th>Max cte</th><th>Avg |Δv|</th><th>Max |Δv|</th>"
      "<th>% of path</th></tr>\n";
  const auto& paper = PaperTable1();
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const auto& t = tracks[i];
    table += "<tr><td>" + std::to_string(i + 1) + "</td><td>" + F(t.at("avg_cte"), 3) + "</td><td>" +
             F(t.at("max_cte"), 3) + "</td><td>" + F(t.at("avg_abs_dv"), 3) + "</td><td>" + F(t.at("max_abs_dv"), 3) +
             "</td><td>" + F(t.at("completion_pct"), 1) + "</td>";
    if (i < paper.size())
      table += "<td>" + F(paper[i].avg_cte, 3) + "</td><td>" + F(paper[i].max_cte, 3) + "</td><td>" +
               F(paper[i].avg_dv, 3) + "</td><td>" + F(paper[i].max_dv, 3) + "</td><td>" + F(paper[i].pct, 1) +
               "</td>";
    else
      table += "<td colspan=\"5\"></td>";
    table += "</tr>\n";
  }
  const auto& a = results.at("average");
  const PaperRow pa = PaperTable1Average();
  table += "<tr class=\"avg\"><td>Avg</td><td>" + F(a.at("avg_cte"), 3) + "</td><td>" + F(a.at("max_cte"), 3) +
           "</td><td>" + F(a.at("avg_abs_dv"), 3) + "</td><td>" + F(a.at("max_abs_dv"), 3) + "</td><td>" +
           F(a.at("completion_pct"), 1) + "</td><td>" + F(pa.avg_cte, 3) + "</td><td>" + F(pa.max_cte, 3) +
           "</td><td>" + F(pa.avg_dv, 3) + "</td><td>" + F(pa.max_dv, 3) + "</td><td>" + F(pa.pct, 1) +
           "</td></tr>\n</table>\n";

  std::string comparison;
  if (FileExists(run + "/compare/comparison.md"))
    comparison = "<h2>Comparison with classical controllers</h2>\n" +
                 MarkdownTableToHtml(ReadFile(run + "/compare/comparison.md"));
  if (FileExists(run + "/robustness/robustness.json")) comparison += RobustnessSection(run + "/robustness");

  const std::string last_wall = progress.rows.empty() ? "" : progress.rows.back().back();
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>pathfollow report: " + Esc(run) +
      "</title>\n<style>body{font-family:Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;color:#222}"
      "table.results{border-collapse:collapse;margin:1em 0;font-size:13px}"
      "table.results td,table.results th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
      "tr.avg{font-weight:bold;background:#f3f3f3}figure.fig{margin:0.5em 0}"
      "pre{background:#f6f6f6;padding:1em;font-size:12px;overflow:auto}</style></head><body>\n"
      "<h1>Deep Deterministic Path Following: reproduction report</h1>\n<p>Run <code>" + Esc(run) + "</code>: " +
      std::to_string(progress.rows.size()) + " training episodes, wall time " + Esc(last_wall) +
      " s. Test tracks: " + std::to_string(tracks.size()) +
      ", policy without noise. Paper: Hess &amp; Ljungbergh, arXiv 2104.06014.</p>\n"
      "<h2>Results on the test tracks (Table I)</h2>\n" + selection_html + table + comparison +
      "<h2>Training (Figure 3)</h2>\n" + figures_html +
      (validation_html.empty() ? "" : "<h2>Validation during training</h2>\n" + validation_html) + "<h2>Test track " + std::to_string(k) +
      " (Figure 4)</h2>\n" + track_html + "<h2>Configuration</h2>\n<pre id=\"config\">" + Esc(config) +
      "</pre>\n</body></html>\n";
  const std::string out = run + "/report.html";
  WriteFileAtomic(out, html);
  return out;
}

}  // namespace pf
