#include "report/render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/io.h"
#include "env/env.h"
#include "common/csv.h"
#include "common/process.h"
#include "common/progress_eta.h"
#include "report/colours.h"
#include "report/html_escape.h"
#include "report/svg_plot.h"

namespace pf {

namespace {

const auto& N = SvgNumber;

struct Drive {
  std::vector<double> t, x, y, theta, s, cte, v;
  std::vector<double> px, py, ps;  // the reference path's waypoints and their arc length
  std::string label;               // "track 6, ddpg"
  std::string colour;              // the controller's, as in the report's figures
};

std::string Extension(const std::string& file) {
  const std::size_t dot = file.rfind('.');
  const std::size_t slash = file.rfind('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return file.substr(dot + 1);
}

Drive LoadDrive(const RenderOptions& o) {
  char name[32];
  std::snprintf(name, sizeof name, "track_%02d", o.track);
  std::string dir = o.dir;
  if (!FileExists(dir + "/" + name + ".csv") && FileExists(dir + "/eval/" + name + ".csv")) dir += "/eval";
  const std::string log_file = dir + "/" + name + ".csv", path_file = dir + "/" + name + "_path.csv";
  if (!FileExists(log_file))
    throw Error(o.dir + ": no " + name + ".csv (an eval folder written by pathfollow eval, or a run with eval/)");
  const Csv log = ReadCsv(log_file), path = ReadCsv(path_file);
  Drive d;
  d.t = log.Column("t", log_file);
  d.x = log.Column("x", log_file);
  d.y = log.Column("y", log_file);
  d.theta = log.Column("theta", log_file);
  d.s = log.Column("s", log_file);
  d.cte = log.Column("cte", log_file);
  d.v = log.Column("v", log_file);
  d.px = path.Column("x", path_file);
  d.py = path.Column("y", path_file);
  if (d.t.empty()) throw Error(log_file + ": no steps");
  if (d.px.size() < 2) throw Error(path_file + ": fewer than two waypoints");
  for (std::size_t i = 0; i < d.t.size(); ++i)
    if (!std::isfinite(d.t[i]) || !std::isfinite(d.x[i]) || !std::isfinite(d.y[i]) || !std::isfinite(d.theta[i]) ||
        !std::isfinite(d.s[i]))
      throw Error(log_file + ":" + std::to_string(i + 2) + ": not a number in t, x, y, theta or s");
  d.ps.assign(d.px.size(), 0.0);
  for (std::size_t i = 1; i < d.px.size(); ++i)
    d.ps[i] = d.ps[i - 1] + std::hypot(d.px[i] - d.px[i - 1], d.py[i] - d.py[i - 1]);
  // Heading unwrapped, so an interpolated rotation never spins the long way round.
  for (std::size_t i = 1; i < d.theta.size(); ++i)
    d.theta[i] = d.theta[i - 1] + std::remainder(d.theta[i] - d.theta[i - 1], 2.0 * M_PI);
  std::string controller = "controller";
  std::string track = "track " + std::to_string(o.track);
  if (FileExists(dir + "/results.json")) {
    const nlohmann::json r = nlohmann::json::parse(ReadFile(dir + "/results.json"), nullptr, /*allow_exceptions=*/false);
    if (r.is_object() && r.contains("controller") && r["controller"].is_string())
      controller = r["controller"].get<std::string>();
    // A folder of paths (--paths): the track is named by its file.
    if (r.is_object() && r.contains("tracks") && r["tracks"].is_array() &&
        static_cast<std::size_t>(o.track) <= r["tracks"].size()) {
      const nlohmann::json& t = r["tracks"][static_cast<std::size_t>(o.track - 1)];
      if (t.is_object() && t.contains("path") && t["path"].is_string()) track = t["path"].get<std::string>();
    }
  }
  d.label = track + ", " + controller;
  d.colour = ControllerColours().Of(controller);
  return d;
}

// The log rows shown: one per frame, at t = frame * speed / fps.
std::vector<std::size_t> FrameRows(const Drive& d, const RenderOptions& o) {
  const double end = o.seconds > 0 ? std::min(d.t.back(), d.t.front() + o.seconds) : d.t.back();
  std::vector<std::size_t> rows;
  std::size_t i = 0;
  for (int f = 0;; ++f) {
    const double t = d.t.front() + f * o.speed / o.fps;
    if (t > end + 1e-9) break;
    while (i + 1 < d.t.size() && d.t[i + 1] <= t + 1e-9) ++i;
    rows.push_back(i);
  }
  return rows;
}

// The look-ahead waypoints at a log row, in the flipped (SVG) frame.
std::string LookaheadPoints(const Drive& d, std::size_t row) {
  std::size_t first = std::upper_bound(d.ps.begin(), d.ps.end(), d.s[row]) - d.ps.begin();
  std::string pts;
  for (int k = 0; k < kLookaheadWaypoints; ++k) {
    const std::size_t i = std::min(first + static_cast<std::size_t>(k), d.px.size() - 1);
    pts += N(d.px[i]) + "," + N(-d.py[i]) + " ";
  }
  return pts;
}

std::string PolylinePoints(const std::vector<double>& x, const std::vector<double>& y, std::size_t n) {
  std::string pts;
  for (std::size_t i = 0; i < n && i < x.size(); ++i) pts += N(x[i]) + "," + N(-y[i]) + " ";
  return pts;
}

std::string ViewBox(const Drive& d, std::size_t row, const RenderOptions& o) {
  const double w = o.view_m, h = o.view_m * o.height / o.width;
  return N(d.x[row] - w / 2) + " " + N(-d.y[row] - h / 2) + " " + N(w) + " " + N(h);
}

// The car, drawn at its rear axle pointing along +x before rotation: a
// 4.5 m x 1.8 m body (the default wheelbase is 2.7 m).
const char* kCarBody =
    "<polygon points=\"-1,-0.9 3.0,-0.9 3.5,0 3.0,0.9 -1,0.9\" fill=\"#1f77b4\" stroke=\"#0b3d62\" "
    "stroke-width=\"0.1\"/>";

std::string SceneStatic(const Drive& d) {
  return "<polyline fill=\"none\" stroke=\"#888\" stroke-width=\"0.25\" stroke-dasharray=\"1,0.6\" points=\"" +
         PolylinePoints(d.px, d.py, d.px.size()) + "\"/>\n";
}

std::string Header(const RenderOptions& o) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(o.width) + "\" height=\"" +
         std::to_string(o.height) + "\" viewBox=\"0 0 " + std::to_string(o.width) + " " +
         std::to_string(o.height) + "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"14\">\n"
         "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

std::string Legend(const Drive& d) {
  return "<text x=\"10\" y=\"40\" fill=\"#888\">- - reference</text><text x=\"110\" y=\"40\" fill=\"" + d.colour +
         "\">driven</text><text x=\"170\" y=\"40\" fill=\"#ff7f0e\">look-ahead waypoints</text>\n";
}

// One frame as a standalone SVG (for the gif/mp4 frames).
std::string FrameSvg(const Drive& d, std::size_t row, const RenderOptions& o) {
  const double deg = d.theta[row] * 180.0 / M_PI;
  std::string s = Header(o) + "<svg x=\"0\" y=\"0\" width=\"" + std::to_string(o.width) + "\" height=\"" +
                  std::to_string(o.height) + "\" viewBox=\"" + ViewBox(d, row, o) + "\">\n" + SceneStatic(d);
  s += "<polyline fill=\"none\" stroke=\"" + d.colour + "\" stroke-width=\"0.2\" points=\"" +
       PolylinePoints(d.x, d.y, row + 1) + "\"/>\n";
  s += "<g transform=\"translate(" + N(d.x[row]) + "," + N(-d.y[row]) + ") rotate(" + N(-deg) + ")\">" + kCarBody +
       "</g>\n";
  s += "<polyline class=\"lookahead\" fill=\"none\" stroke=\"#ff7f0e\" stroke-width=\"0.5\" stroke-linecap=\"round\" "
       "stroke-dasharray=\"0,1.9\" points=\"" + LookaheadPoints(d, row) + "\"/>\n</svg>\n";
  char info[128];
  std::snprintf(info, sizeof info, "  ·  t = %.1f s  ·  v = %.2f m/s  ·  cte = %.3f m", d.t[row], d.v[row],
                d.cte[row]);
  s += "<text x=\"10\" y=\"20\">" + HtmlEscape(d.label) + info + "</text>\n" + Legend(d) + "</svg>\n";
  return s;
}

// The whole drive as one SVG animated with SMIL: the view box, the car's
// pose and the look-ahead waypoints change per frame over the reference and
// the whole driven line.
std::string AnimatedSvg(const Drive& d, const std::vector<std::size_t>& rows, const RenderOptions& o) {
  const std::string dur = N(rows.size() / o.fps) + "s";
  std::string views, moves, turns, lookahead;
  for (std::size_t f = 0; f < rows.size(); ++f) {
    const std::size_t r = rows[f];
    const std::string sep = f ? ";" : "";
    views += sep + ViewBox(d, r, o);
    moves += sep + N(d.x[r]) + "," + N(-d.y[r]);
    turns += sep + N(-d.theta[r] * 180.0 / M_PI);
    lookahead += sep + LookaheadPoints(d, r);
  }
  const std::string anim = "dur=\"" + dur + "\" repeatCount=\"indefinite\"";
  std::string s = Header(o) + "<svg x=\"0\" y=\"0\" width=\"" + std::to_string(o.width) + "\" height=\"" +
                  std::to_string(o.height) + "\" viewBox=\"" + ViewBox(d, rows.front(), o) + "\">\n";
  s += "<animate attributeName=\"viewBox\" calcMode=\"discrete\" values=\"" + views + "\" " + anim + "/>\n";
  s += SceneStatic(d);
  s += "<polyline fill=\"none\" stroke=\"" + d.colour + "\" stroke-width=\"0.2\" points=\"" +
       PolylinePoints(d.x, d.y, rows.back() + 1) + "\"/>\n";
  s += "<g><animateTransform attributeName=\"transform\" type=\"translate\" calcMode=\"discrete\" values=\"" + moves +
       "\" " + anim + "/><g><animateTransform attributeName=\"transform\" type=\"rotate\" calcMode=\"discrete\" "
       "values=\"" + turns + "\" " + anim + "/>" + kCarBody + "</g></g>\n";
  s += "<polyline class=\"lookahead\" fill=\"none\" stroke=\"#ff7f0e\" stroke-width=\"0.5\" stroke-linecap=\"round\" "
       "stroke-dasharray=\"0,1.9\" points=\"" + LookaheadPoints(d, rows.front()) + "\">\n<animate "
       "attributeName=\"points\" calcMode=\"discrete\" values=\"" + lookahead + "\" " + anim + "/></polyline>\n</svg>\n";
  s += "<text x=\"10\" y=\"20\">" + HtmlEscape(d.label) + " (" + N(d.t[rows.back()] - d.t.front()) + " s, " +
       N(o.speed) + "x)</text>\n" + Legend(d) + "</svg>\n";
  return s;
}

// Runs a tool; pf::Error with the tool's own last line of stderr if it fails.
void RunOrThrow(const std::vector<std::string>& argv, const std::string& what) {
  const ToolRun run = RunTool(argv);
  if (run.status != 0)
    throw Error("render: " + argv[0] + " failed " + what + " (status " + std::to_string(run.status) +
                "): " + run.LastError());
}

void EncodeVideo(const Drive& d, const std::vector<std::size_t>& rows, const RenderOptions& o,
                 const std::string& ext) {
  if (!ToolOnPath("rsvg-convert") || !ToolOnPath("ffmpeg"))
    throw Error("render: " + o.out + " needs rsvg-convert and ffmpeg (Debian librsvg2-bin and ffmpeg; "
                "scripts/install_deps.sh installs them), or write an animated .svg");
  CheckOutputPath(o.out);
  // Every file name handed to a tool is absolute: never read as an option.
  const std::string out = std::filesystem::absolute(o.out).lexically_normal().string();
  const std::string frames = out + ".frames.tmp";
  std::filesystem::remove_all(frames);
  MakeDirs(frames);
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup{frames};
  ProgressEta progress("render: frame", static_cast<int>(rows.size()), o.progress);
  for (std::size_t f = 0; f < rows.size(); ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "/%05zu", f);
    const std::string svg = frames + name + ".svg";
    WriteFileAtomic(svg, FrameSvg(d, rows[f], o));
    RunOrThrow({"rsvg-convert", "--output", frames + name + ".png", svg}, "on frame " + std::to_string(f));
    progress.Step(static_cast<int>(f + 1));
  }
  progress.Finish();
  if (o.progress) std::fprintf(o.progress, "render: encoding %s with ffmpeg\n", o.out.c_str());
  const std::string tmp = frames + "/out." + ext;
  std::vector<std::string> argv = {"ffmpeg", "-nostdin", "-y", "-loglevel", "error", "-framerate", N(o.fps),
                                   "-i", frames + "/%05d.png"};
  if (ext == "gif")
    argv.insert(argv.end(), {"-vf", "split[a][b];[a]palettegen[p];[b][p]paletteuse"});
  else
    argv.insert(argv.end(), {"-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart"});
  argv.push_back(tmp);
  RunOrThrow(argv, "to encode " + o.out);
  std::filesystem::rename(tmp, out);
}

}  // namespace

std::string RenderOptions::Validate() const {
  if (track < 1 || track > 10000) return "render: --track " + std::to_string(track) + ": must be in [1, 10000]";
  if (!(fps >= 1 && fps <= 60)) return "render: --fps must be in [1, 60]";
  if (!(speed >= 0.1 && speed <= 100)) return "render: --speed must be in [0.1, 100]";
  if (!(seconds >= 0 && std::isfinite(seconds))) return "render: --seconds must be >= 0";
  if (!(view_m >= 5 && view_m <= 1000)) return "render: --view must be in [5, 1000] m";
  if (width < 16 || height < 16 || width % 2 || height % 2) return "render: width and height must be even, >= 16";
  const std::string ext = Extension(out);
  if (ext != "svg" && ext != "gif" && ext != "mp4")
    return "render: --out " + out + ": expected a .svg, .gif or .mp4 file";
  return "";
}

int RenderTrack(const RenderOptions& o) {
  if (const std::string err = o.Validate(); !err.empty()) throw Error(err);
  const Drive d = LoadDrive(o);
  const std::vector<std::size_t> rows = FrameRows(d, o);
  const std::string ext = Extension(o.out);
  if (ext == "svg")
    WriteFileAtomic(o.out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + AnimatedSvg(d, rows, o));
  else
    EncodeVideo(d, rows, o, ext);
  return static_cast<int>(rows.size());
}

}  // namespace pf
