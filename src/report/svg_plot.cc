#include "report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace pf {

namespace {

std::string N(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

// Tick step of 1, 2 or 5 x 10^k giving about `target` ticks.
double NiceStep(double span, int target) {
  const double raw = span / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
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

std::string RenderSvg(const PlotSpec& p) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Series& s : p.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (std::isfinite(p.y_lo) && std::isfinite(p.y_hi) && p.y_hi > p.y_lo) y0 = p.y_lo, y1 = p.y_hi;
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double ml = 62, mr = p.legend && p.legend_outside ? 176 : 16, mt = p.title.empty() ? 14 : 30, mb = 42;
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
  }
  auto X = [&](double x) { return ml + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double y) { return mt + ph - (y - y0) / (y1 - y0) * ph; };

  std::string o = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(p.width) + "\" height=\"" +
                  std::to_string(p.height) + "\" viewBox=\"0 0 " + std::to_string(p.width) + " " +
                  std::to_string(p.height) + "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"11\">\n";
  o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!p.title.empty())
    o += "<text x=\"" + N(ml) + "\" y=\"18\" font-size=\"13\" font-weight=\"bold\">" + Escape(p.title) + "</text>\n";
  // Grid and ticks.
  const double xs = NiceStep(x1 - x0, 8), ys = NiceStep(y1 - y0, 5);
  for (double t = std::ceil(x0 / xs) * xs; t <= x1 + 1e-9 * xs; t += xs) {
    o += "<line x1=\"" + N(X(t)) + "\" y1=\"" + N(mt) + "\" x2=\"" + N(X(t)) + "\" y2=\"" + N(mt + ph) +
         "\" stroke=\"#e5e5e5\"/>\n";
    o += "<text x=\"" + N(X(t)) + "\" y=\"" + N(mt + ph + 14) + "\" text-anchor=\"middle\">" + TickLabel(t, xs) +
         "</text>\n";
  }
  for (double t = std::ceil(y0 / ys) * ys; t <= y1 + 1e-9 * ys; t += ys) {
    o += "<line x1=\"" + N(ml) + "\" y1=\"" + N(Y(t)) + "\" x2=\"" + N(ml + pw) + "\" y2=\"" + N(Y(t)) +
         "\" stroke=\"#e5e5e5\"/>\n";
    o += "<text x=\"" + N(ml - 5) + "\" y=\"" + N(Y(t) + 4) + "\" text-anchor=\"end\">" + TickLabel(t, ys) +
         "</text>\n";
  }
  o += "<rect x=\"" + N(ml) + "\" y=\"" + N(mt) + "\" width=\"" + N(pw) + "\" height=\"" + N(ph) +
       "\" fill=\"none\" stroke=\"#333\"/>\n";
  o += "<text x=\"" + N(ml + pw / 2) + "\" y=\"" + N(p.height - 8) + "\" text-anchor=\"middle\">" +
       Escape(p.x_label) + "</text>\n";
  o += "<text transform=\"translate(14," + N(mt + ph / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       Escape(p.y_label) + "</text>\n";
  // Series, clipped to the plot area.
  o += "<clipPath id=\"c" + std::to_string(std::hash<std::string>{}(p.title + p.y_label) % 100000) +
       "\"><rect x=\"" + N(ml) + "\" y=\"" + N(mt) + "\" width=\"" + N(pw) + "\" height=\"" + N(ph) +
       "\"/></clipPath>\n";
  const std::string clip = "c" + std::to_string(std::hash<std::string>{}(p.title + p.y_label) % 100000);
  for (const Series& s : p.series) {
    std::string pts;
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      pts += N(X(s.x[i])) + "," + N(Y(s.y[i])) + " ";
    }
    o += "<polyline class=\"series\" clip-path=\"url(#" + clip + ")\" fill=\"none\" stroke=\"" + s.color +
         "\" stroke-width=\"" + N(s.width) + "\" stroke-opacity=\"" + N(s.opacity) + "\"" +
         (s.dashed ? " stroke-dasharray=\"5,3\"" : "") + " points=\"" + pts + "\"/>\n";
  }
  for (const VMarker& m : p.markers) {
    if (m.x < x0 || m.x > x1) continue;
    o += "<line x1=\"" + N(X(m.x)) + "\" y1=\"" + N(mt) + "\" x2=\"" + N(X(m.x)) + "\" y2=\"" + N(mt + ph) +
         "\" stroke=\"#d62728\" stroke-dasharray=\"4,3\"/>\n";
    // Label at mid-height, clear of the legend (top right) and of curves
    // that saturate at the top of the plot.
    o += "<text x=\"" + N(X(m.x) + 4) + "\" y=\"" + N(mt + 0.55 * ph) + "\" fill=\"#d62728\">" + Escape(m.label) +
         "</text>\n";
  }
  if (p.legend) {
    int entries = 0;
    for (const Series& s : p.series) entries += s.label.empty() ? 0 : 1;
    if (entries > 0 && !p.legend_outside)
      o += "<rect x=\"" + N(ml + pw - 156) + "\" y=\"" + N(mt + 1) + "\" width=\"155\" height=\"" +
           N(14.0 * entries + 4) + "\" fill=\"white\" fill-opacity=\"0.85\"/>\n";
    double ly = mt + 8;
    for (const Series& s : p.series) {
      if (s.label.empty()) continue;
      const double lx = p.legend_outside ? ml + pw + 12 : ml + pw - 150;
      o += "<line x1=\"" + N(lx) + "\" y1=\"" + N(ly) + "\" x2=\"" + N(lx + 18) + "\" y2=\"" + N(ly) +
           "\" stroke=\"" + s.color + "\" stroke-width=\"2\"" + (s.dashed ? " stroke-dasharray=\"5,3\"" : "") +
           "/>\n<text x=\"" + N(lx + 22) + "\" y=\"" + N(ly + 4) + "\">" + Escape(s.label) + "</text>\n";
      ly += 14;
    }
  }
  o += "</svg>\n";
  return o;
}

std::string SvgFile(const PlotSpec& spec) { return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + RenderSvg(spec); }

}  // namespace pf
