#include "report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "report/html_escape.h"
#include "report/seed_stats.h"

namespace pf {

std::string SvgNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

namespace {

const auto& N = SvgNumber;

// Tick step of 1, 2 or 5 x 10^k giving about `target` ticks; 0 (no ticks)
// where the span is no positive finite number or too small to step through
// at its magnitude (an axis of equal huge values).
double NiceStep(double span, int target) {
  const double raw = span / std::max(target, 1);
  if (!(raw > 0.0) || !std::isfinite(raw)) return 0.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  if (!(mag > 0.0) || !std::isfinite(mag)) return 0.0;
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

std::string TickLabel(double v, double step) {
  char buf[32];
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 6), std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

}  // namespace

std::vector<double> MovingAverage(const std::vector<double>& v, int window) {
  std::vector<double> out(v.size());
  const int half = std::max(window, 1) / 2;
  std::vector<double> prefix(v.size() + 1, 0.0);
  for (std::size_t i = 0; i < v.size(); ++i) prefix[i + 1] = prefix[i] + v[i];
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::size_t lo = i >= static_cast<std::size_t>(half) ? i - half : 0;
    const std::size_t hi = std::min(v.size(), i + half + 1);
    out[i] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return out;
}

double FiniteQuantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return Quantile(std::move(v), std::clamp(q, 0.0, 1.0));
}

namespace {

// Rough width of a label in the 11 px sans-serif font used throughout [px].
double TextWidth(const std::string& s) {
  std::size_t chars = 0;
  for (unsigned char c : s) chars += (c & 0xC0) != 0x80;  // UTF-8: count code points
  return 6.2 * static_cast<double>(chars);
}

struct Box {
  double x0, x1, y0, y1;
};

// Whether two boxes overlap.
bool Overlap(const Box& a, const Box& b) { return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1; }

// Whether the segment a-b meets the box (Liang-Barsky clipping).
bool SegmentMeetsBox(double ax, double ay, double bx, double by, const Box& box) {
  double t0 = 0.0, t1 = 1.0;
  const double dx = bx - ax, dy = by - ay;
  const double p[4] = {-dx, dx, -dy, dy}, q[4] = {ax - box.x0, box.x1 - ax, ay - box.y0, box.y1 - ay};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return false;
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0) t0 = std::max(t0, t); else t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  return true;
}

// A polyline of the series' finite points mapped through X and Y.
template <typename MapX, typename MapY>
std::string Polyline(const Series& s, const MapX& X, const MapY& Y, const std::string& clip, double width_scale) {
  const std::string name = s.label.empty() ? "" : " data-name=\"" + HtmlEscape(s.label) + "\"";
  if (s.dots) {
    std::string g = "<g class=\"dots\"" + name + " clip-path=\"url(#" + clip + ")\" fill=\"" + s.color +
                    "\" fill-opacity=\"" + N(s.opacity) + "\">";
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
        g += "<circle cx=\"" + N(X(s.x[i])) + "\" cy=\"" + N(Y(s.y[i])) + "\" r=\"" + N(s.width * width_scale) + "\"/>";
    return g + "</g>\n";
  }
  std::string pts;
  const std::size_t n = std::min(s.x.size(), s.y.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
    pts += N(X(s.x[i])) + "," + N(Y(s.y[i])) + " ";
  }
  return "<polyline class=\"series\"" + name +
         " clip-path=\"url(#" + clip + ")\" fill=\"none\" stroke=\"" + s.color +
         "\" stroke-width=\"" + N(s.width * width_scale) + "\" stroke-opacity=\"" + N(s.opacity) + "\"" +
         (s.dashed ? " stroke-dasharray=\"5,3\"" : "") + " points=\"" + pts + "\"/>\n";
}

std::string ClipPath(const std::string& id, double x, double y, double w, double h) {
  return "<clipPath id=\"" + id + "\"><rect x=\"" + N(x) + "\" y=\"" + N(y) + "\" width=\"" + N(w) + "\" height=\"" +
         N(h) + "\"/></clipPath>\n";
}

// Never in a figure's text: HtmlEscape replaces control characters.
constexpr const char* kClipIdPlaceholder = "\x01clip\x01";

// `svg` with kClipIdPlaceholder replaced by "c" + 16 hex digits of its FNV-1a
// hash: stable across runs and machines, so reports stay byte-identical.
std::string WithClipIds(const std::string& svg) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const char c : svg) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  char id[24];
  std::snprintf(id, sizeof id, "c%016llx", static_cast<unsigned long long>(h));
  std::string out;
  out.reserve(svg.size() + 64);
  const std::string placeholder = kClipIdPlaceholder;
  std::size_t from = 0;
  for (std::size_t at; (at = svg.find(placeholder, from)) != std::string::npos; from = at + placeholder.size())
    out.append(svg, from, at - from).append(id);
  return out.append(svg, from, std::string::npos);
}

}  // namespace

std::string RenderSvg(const PlotSpec& p) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Series& s : p.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      if (s.robust) continue;
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
    if (s.robust && n > 0) {
      const std::vector<double> y(s.y.begin(), s.y.begin() + static_cast<std::ptrdiff_t>(n));
      const double lo = FiniteQuantile(y, 0.02), hi = FiniteQuantile(y, 0.98);
      if (std::isfinite(lo)) y0 = std::min(y0, lo), y1 = std::max(y1, hi);
    }
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1;
  if (!std::isfinite(y0)) y0 = 0, y1 = 1;
  if (std::isfinite(p.y_lo) && std::isfinite(p.y_hi) && p.y_hi > p.y_lo) y0 = p.y_lo, y1 = p.y_hi;
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  // Values so large that 1 is below their resolution: a relative width.
  if (!(x1 > x0)) x0 -= 1e-6 * std::abs(x0), x1 += 1e-6 * std::abs(x1);
  if (!(y1 > y0)) y0 -= 1e-6 * std::abs(y0), y1 += 1e-6 * std::abs(y1);
  double legend_width = 0;
  for (const Series& s : p.series)
    if (!s.label.empty()) legend_width = std::max(legend_width, 40.0 + TextWidth(s.label));
  const double ml = 62, mr = p.legend && p.legend_outside && legend_width > 0 ? legend_width + 8 : 16;
  const double mt = p.title.empty() ? 14 : 30, mb = 42;
  const double pw = p.width - ml - mr, ph = p.height - mt - mb;
  if (p.equal_aspect) {
    // Widen the smaller span so one metre is the same on both axes, with a
    // margin so the line never touches the frame.
    const double sx = (x1 - x0) / pw, sy = (y1 - y0) / ph, s = 1.06 * std::max(sx, sy);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * s * pw, x1 = cx + 0.5 * s * pw;
    y0 = cy - 0.5 * s * ph, y1 = cy + 0.5 * s * ph;
  } else {
    const double pad = 0.04 * (y1 - y0);
    y0 -= pad, y1 += pad;
    // A scatter's dots on the data's ends stay whole inside the frame.
    if (std::any_of(p.series.begin(), p.series.end(), [](const Series& s) { return s.dots; })) {
      const double xpad = 0.03 * (x1 - x0);
      x0 -= xpad, x1 += xpad;
    }
  }
  auto X = [&](double x) { return ml + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double y) { return mt + ph - (y - y0) / (y1 - y0) * ph; };
  // Ids of clip paths must be unique within a page that inlines many plots
  // (a browser clips with the first element of an id): the placeholder is
  // replaced by a hash of the whole figure once it is drawn, so two figures
  // share an id only if they are the same figure.
  const std::string id = kClipIdPlaceholder;

  std::string o = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(p.width) + "\" height=\"" +
                  std::to_string(p.height) + "\" viewBox=\"0 0 " + std::to_string(p.width) + " " +
                  std::to_string(p.height) + "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"11\">\n";
  o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!p.title.empty())
    o += "<text x=\"" + N(ml) + "\" y=\"18\" font-size=\"13\" font-weight=\"bold\">" + HtmlEscape(p.title) + "</text>\n";
  // Grid and ticks.
  const double xs = NiceStep(x1 - x0, 8), ys = NiceStep(y1 - y0, 5);
  // At most 100 ticks an axis: a step that cannot advance (huge values) draws none.
  const auto ticks = [](double lo, double hi, double step) {
    std::vector<double> out;
    if (!(step > 0.0)) return out;
    for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step && out.size() < 100; t += step) {
      if (!out.empty() && !(t > out.back())) return std::vector<double>{};
      out.push_back(t);
    }
    return out;
  };
  for (double t : ticks(x0, x1, xs)) {
    o += "<line x1=\"" + N(X(t)) + "\" y1=\"" + N(mt) + "\" x2=\"" + N(X(t)) + "\" y2=\"" + N(mt + ph) +
         "\" stroke=\"#e5e5e5\"/>\n";
    o += "<text x=\"" + N(X(t)) + "\" y=\"" + N(mt + ph + 14) + "\" text-anchor=\"middle\">" + TickLabel(t, xs) +
         "</text>\n";
  }
  for (double t : ticks(y0, y1, ys)) {
    o += "<line x1=\"" + N(ml) + "\" y1=\"" + N(Y(t)) + "\" x2=\"" + N(ml + pw) + "\" y2=\"" + N(Y(t)) +
         "\" stroke=\"#e5e5e5\"/>\n";
    o += "<text x=\"" + N(ml - 5) + "\" y=\"" + N(Y(t) + 4) + "\" text-anchor=\"end\">" + TickLabel(t, ys) +
         "</text>\n";
  }
  o += "<rect x=\"" + N(ml) + "\" y=\"" + N(mt) + "\" width=\"" + N(pw) + "\" height=\"" + N(ph) +
       "\" fill=\"none\" stroke=\"#333\"/>\n";
  o += "<text x=\"" + N(ml + pw / 2) + "\" y=\"" + N(p.height - 8) + "\" text-anchor=\"middle\">" +
       HtmlEscape(p.x_label) + "</text>\n";
  o += "<text transform=\"translate(14," + N(mt + ph / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       HtmlEscape(p.y_label) + "</text>\n";
  // Series, clipped to the plot area.
  o += ClipPath(id, ml, mt, pw, ph);
  for (const Series& s : p.series) o += Polyline(s, X, Y, id, 1.0);
  for (const VMarker& m : p.markers) {
    if (m.x < x0 || m.x > x1) continue;
    o += "<line x1=\"" + N(X(m.x)) + "\" y1=\"" + N(mt) + "\" x2=\"" + N(X(m.x)) + "\" y2=\"" + N(mt + ph) +
         "\" stroke=\"#d62728\" stroke-dasharray=\"4,3\"/>\n";
    // Label at mid-height, clear of curves that saturate at the top of the
    // plot; left of the line when it would run past the plot's right edge
    // (a marker on the last episode).
    const bool left = X(m.x) + 4 + TextWidth(m.label) > ml + pw;
    o += "<text x=\"" + N(left ? X(m.x) - 4 : X(m.x) + 4) + "\" y=\"" + N(mt + 0.55 * ph) + "\"" +
         (left ? " text-anchor=\"end\"" : "") + " fill=\"#d62728\">" + HtmlEscape(m.label) + "</text>\n";
  }
  if (p.inset.active()) {
    // The inset goes where it covers no line (and not the window it
    // magnifies): the largest box, corners first, that no segment of any
    // series crosses; where every box is crossed, the one crossed least.
    const double iw0 = 0.36 * pw, ih0 = 0.45 * ph, gap = 6;
    Inset w = p.inset;
    if (p.equal_aspect) {  // the same metre on both axes of the inset too
      const double s = std::max((w.x1 - w.x0) / iw0, (w.y1 - w.y0) / ih0);
      const double cx = 0.5 * (w.x0 + w.x1), cy = 0.5 * (w.y0 + w.y1);
      w.x0 = cx - 0.5 * s * iw0, w.x1 = cx + 0.5 * s * iw0;
      w.y0 = cy - 0.5 * s * ih0, w.y1 = cy + 0.5 * s * ih0;
    }
    const Box window = {X(w.x0) - gap, X(w.x1) + gap, Y(w.y1) - gap, Y(w.y0) + gap};
    std::vector<Box> candidates;
    for (const double f : {1.0, 0.85, 0.7, 0.55, 0.42}) {
      const double iw = f * iw0, ih = f * ih0;
      const double left = ml + gap, right = ml + pw - iw - gap, top = mt + gap, bottom = mt + ph - ih - gap;
      for (const double cy : {top, bottom})
        for (const double cx : {right, left}) candidates.push_back({cx, cx + iw, cy, cy + ih});
      for (int j = 0; j <= 6; ++j)
        for (int i = 0; i <= 8; ++i) {
          const double cx = left + (right - left) * i / 8.0, cy = top + (bottom - top) * j / 6.0;
          candidates.push_back({cx, cx + iw, cy, cy + ih});
        }
    }
    std::size_t best = 0, best_hits = std::numeric_limits<std::size_t>::max();
    for (std::size_t c = 0; c < candidates.size() && best_hits > 0; ++c) {
      const Box& b = candidates[c];
      std::size_t hits = Overlap(b, window) ? 1 : 0;
      for (const Series& s : p.series) {
        const std::size_t n = std::min(s.x.size(), s.y.size());
        bool have = false;
        double ax = 0, ay = 0;
        for (std::size_t i = 0; i < n && hits < best_hits; ++i) {
          if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
            have = false;
            continue;
          }
          const double bx = X(s.x[i]), by = Y(s.y[i]);
          hits += SegmentMeetsBox(have ? ax : bx, have ? ay : by, bx, by, b);
          ax = bx, ay = by, have = !s.dots;
        }
      }
      if (hits < best_hits) best = c, best_hits = hits;
    }
    const Box b = candidates[best];
    o += "<rect class=\"inset-window\" x=\"" + N(X(w.x0)) + "\" y=\"" + N(Y(w.y1)) + "\" width=\"" +
         N(X(w.x1) - X(w.x0)) + "\" height=\"" + N(Y(w.y0) - Y(w.y1)) + "\" fill=\"none\" stroke=\"#333\"/>\n";
    o += "<rect class=\"inset\" x=\"" + N(b.x0) + "\" y=\"" + N(b.y0) + "\" width=\"" + N(b.x1 - b.x0) +
         "\" height=\"" + N(b.y1 - b.y0) + "\" fill=\"white\" stroke=\"#333\"/>\n";
    auto IX = [&](double x) { return b.x0 + (x - w.x0) / (w.x1 - w.x0) * (b.x1 - b.x0); };
    auto IY = [&](double y) { return b.y1 - (y - w.y0) / (w.y1 - w.y0) * (b.y1 - b.y0); };
    o += ClipPath(id + "i", b.x0, b.y0, b.x1 - b.x0, b.y1 - b.y0);
    for (const Series& s : p.series) o += Polyline(s, IX, IY, id + "i", 1.3);
    // The label fits the inset: squeezed to its width where it is longer.
    const double room = b.x1 - b.x0 - 8;
    if (!w.label.empty())
      o += "<text x=\"" + N(b.x0 + 4) + "\" y=\"" + N(b.y0 + 12) + "\"" +
           (TextWidth(w.label) > room ? " textLength=\"" + N(room) + "\" lengthAdjust=\"spacingAndGlyphs\"" : "") +
           ">" + HtmlEscape(w.label) + "</text>\n";
  }
  if (p.legend) {
    int entries = 0;
    for (const Series& s : p.series) entries += s.label.empty() ? 0 : 1;
    if (entries > 0 && !p.legend_outside)
      o += "<rect x=\"" + N(ml + pw - legend_width - 6) + "\" y=\"" + N(mt + 1) + "\" width=\"" + N(legend_width + 5) +
           "\" height=\"" + N(14.0 * entries + 4) + "\" fill=\"white\" fill-opacity=\"0.85\"/>\n";
    double ly = mt + 8;
    for (const Series& s : p.series) {
      if (s.label.empty()) continue;
      const double lx = p.legend_outside ? ml + pw + 10 : ml + pw - legend_width;
      o += (s.dots ? "<circle cx=\"" + N(lx + 9) + "\" cy=\"" + N(ly) + "\" r=\"3\" fill=\"" + s.color + "\"/>\n"
                   : "<line x1=\"" + N(lx) + "\" y1=\"" + N(ly) + "\" x2=\"" + N(lx + 18) + "\" y2=\"" + N(ly) +
                         "\" stroke=\"" + s.color + "\" stroke-width=\"2\"" +
                         (s.dashed ? " stroke-dasharray=\"5,3\"" : "") + "/>\n") +
           "<text x=\"" + N(lx + 22) + "\" y=\"" + N(ly + 4) + "\">" + HtmlEscape(s.label) + "</text>\n";
      ly += 14;
    }
  }
  o += "</svg>\n";
  return WithClipIds(o);
}

std::string SvgFile(const PlotSpec& spec) { return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + RenderSvg(spec); }

namespace {

// Red - yellow - green (ColorBrewer RdYlGn's ends and middle), t in [0, 1].
std::string ScaleColour(double t) {
  const double stops[3][3] = {{215, 48, 39}, {254, 224, 139}, {26, 152, 80}};
  t = std::clamp(t, 0.0, 1.0);
  const int k = t < 0.5 ? 0 : 1;
  const double f = t < 0.5 ? 2.0 * t : 2.0 * t - 1.0;
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(std::lround(stops[k][0] + f * (stops[k + 1][0] - stops[k][0]))),
                static_cast<int>(std::lround(stops[k][1] + f * (stops[k + 1][1] - stops[k][1]))),
                static_cast<int>(std::lround(stops[k][2] + f * (stops[k + 1][2] - stops[k][2]))));
  return buf;
}

}  // namespace

std::string HeatmapSvgFile(const HeatmapSpec& p) {
  const std::size_t rows = p.y_ticks.size(), cols = p.x_ticks.size();
  double tick_width = 0;
  for (const std::string& t : p.y_ticks) tick_width = std::max(tick_width, TextWidth(t));
  const double ml = 30 + tick_width + 6, mt = p.title.empty() ? 30 : 48, mb = 44, gap = 16, bar = 40;
  const double pw = static_cast<double>(cols) * p.cell_width, ph = static_cast<double>(rows) * p.cell_height;
  const std::size_t n = std::max<std::size_t>(p.panels.size(), 1);
  double title_width = 0;
  for (const HeatmapPanel& panel : p.panels) title_width = std::max(title_width, TextWidth(panel.title));
  const double panel_width = std::max(pw, title_width);
  const int width = static_cast<int>(std::ceil(ml + n * panel_width + (n - 1) * gap + bar + 24));
  const int height = static_cast<int>(std::ceil(mt + ph + mb + 16));
  std::string o = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
                  std::to_string(width) + "\" height=\"" + std::to_string(height) + "\" viewBox=\"0 0 " +
                  std::to_string(width) + " " + std::to_string(height) +
                  "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"11\">\n";
  o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!p.title.empty())
    o += "<text x=\"" + N(ml) + "\" y=\"18\" font-size=\"13\" font-weight=\"bold\">" + HtmlEscape(p.title) + "</text>\n";
  auto t_of = [&](double v) {
    const double t = p.hi > p.lo ? (v - p.lo) / (p.hi - p.lo) : 1.0;
    return p.high_is_good ? t : 1.0 - t;
  };
  for (std::size_t k = 0; k < p.panels.size(); ++k) {
    const HeatmapPanel& panel = p.panels[k];
    const double x0 = ml + static_cast<double>(k) * (panel_width + gap);
    o += "<text x=\"" + N(x0 + pw / 2) + "\" y=\"" + N(mt - 8) + "\" text-anchor=\"middle\" font-weight=\"bold\">" +
         HtmlEscape(panel.title) + "</text>\n";
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t c = 0; c < cols; ++c) {
        const double v = r < panel.values.size() && c < panel.values[r].size()
                             ? panel.values[r][c]
                             : std::numeric_limits<double>::quiet_NaN();
        const double cx = x0 + static_cast<double>(c) * p.cell_width;
        const double cy = mt + ph - static_cast<double>(r + 1) * p.cell_height;
        o += "<rect class=\"cell\" x=\"" + N(cx) + "\" y=\"" + N(cy) + "\" width=\"" + N(p.cell_width) +
             "\" height=\"" + N(p.cell_height) + "\" fill=\"" + (std::isfinite(v) ? ScaleColour(t_of(v)) : "#cccccc") +
             "\" stroke=\"white\"/>\n";
        if (r < panel.labels.size() && c < panel.labels[r].size() && !panel.labels[r][c].empty())
          o += "<text x=\"" + N(cx + p.cell_width / 2.0) + "\" y=\"" + N(cy + p.cell_height / 2.0 + 4) +
               "\" text-anchor=\"middle\">" + HtmlEscape(panel.labels[r][c]) + "</text>\n";
      }
    for (std::size_t c = 0; c < cols; ++c)
      o += "<text x=\"" + N(x0 + (static_cast<double>(c) + 0.5) * p.cell_width) + "\" y=\"" + N(mt + ph + 14) +
           "\" text-anchor=\"middle\">" + HtmlEscape(p.x_ticks[c]) + "</text>\n";
    o += "<text x=\"" + N(x0 + pw / 2) + "\" y=\"" + N(mt + ph + 32) + "\" text-anchor=\"middle\">" +
         HtmlEscape(p.x_label) + "</text>\n";
  }
  for (std::size_t r = 0; r < rows; ++r)
    o += "<text x=\"" + N(ml - 5) + "\" y=\"" + N(mt + ph - (static_cast<double>(r) + 0.5) * p.cell_height + 4) +
         "\" text-anchor=\"end\">" + HtmlEscape(p.y_ticks[r]) + "</text>\n";
  o += "<text transform=\"translate(14," + N(mt + ph / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       HtmlEscape(p.y_label) + "</text>\n";
  // The colour scale: best at the top.
  const double bx = ml + n * panel_width + (n - 1) * gap + 10;
  const int steps = 10;
  for (int i = 0; i < steps; ++i) {
    const double t = 1.0 - (i + 0.5) / steps;
    o += "<rect x=\"" + N(bx) + "\" y=\"" + N(mt + i * ph / steps) + "\" width=\"10\" height=\"" + N(ph / steps + 0.5) +
         "\" fill=\"" + ScaleColour(t) + "\"/>\n";
  }
  const double best = p.high_is_good ? p.hi : p.lo, worst = p.high_is_good ? p.lo : p.hi;
  const double nice = p.hi > p.lo ? NiceStep(p.hi - p.lo, 5) : 0.0;
  const double label_step = nice > 0.0 ? nice : 1.0;
  o += "<text x=\"" + N(bx + 13) + "\" y=\"" + N(mt + 8) + "\">" + TickLabel(best, label_step) + "</text>\n";
  o += "<text x=\"" + N(bx + 13) + "\" y=\"" + N(mt + ph) + "\">" + TickLabel(worst, label_step) + "</text>\n";
  if (!p.scale_label.empty())
    o += "<text x=\"" + N(ml) + "\" y=\"" + N(height - 6.0) + "\" fill=\"#555\">" + HtmlEscape(p.scale_label) + "</text>\n";
  o += "</svg>\n";
  return o;
}

}  // namespace pf
