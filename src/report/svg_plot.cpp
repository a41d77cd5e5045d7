#include "report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace hairceres {
namespace {

bool Usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0.0); }

// Data to axis coordinate (log10 on log axes).
double AxisValue(double v, bool log) { return log ? std::log10(v) : v; }

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

// Widens a degenerate or empty range and pads it a little.
Range Padded(Range r, bool log) {
  if (r.empty()) return log ? Range{0.0, 1.0} : Range{0.0, 1.0};
  if (r.hi - r.lo < 1e-12 * std::max(1.0, std::abs(r.hi))) {
    const double d = log ? 0.5 : std::max(1e-3, 0.1 * std::abs(r.hi));
    return {r.lo - d, r.hi + d};
  }
  const double pad = 0.06 * (r.hi - r.lo);
  return {r.lo - pad, r.hi + pad};
}

std::string Fixed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

}  // namespace

std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string ShortNumber(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  const double a = std::abs(v);
  if (a != 0.0 && (a < 1e-3 || a >= 1e5)) std::snprintf(buf, sizeof buf, "%.2e", v);
  else std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::vector<double> AxisTicks(double lo, double hi, bool log) {
  std::vector<double> ticks;
  if (!(lo < hi)) return {lo};
  if (log) {
    const double a = std::log10(lo), b = std::log10(hi);
    const bool few_decades = b - a < 2.5;
    for (int e = int(std::floor(a)); e <= int(std::ceil(b)); ++e) {
      for (double m : few_decades ? std::vector<double>{1, 2, 5} : std::vector<double>{1}) {
        const double t = m * std::pow(10.0, e);
        if (t >= lo * (1 - 1e-9) && t <= hi * (1 + 1e-9)) ticks.push_back(t);
      }
    }
    if (ticks.size() < 2) ticks = {lo, hi};
    return ticks;
  }
  const double raw = (hi - lo) / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

namespace {

// The plot area inside its margins, and data to pixel coordinates.
struct Frame {
  PlotOptions o;
  Range xr, yr;
  double left = 64, right = 12, top = 0, bottom = 44, w = 0, h = 0;
  double px(double v) const { return left + (AxisValue(v, o.log_x) - xr.lo) / (xr.hi - xr.lo) * w; }
  double py(double v) const { return top + h - (AxisValue(v, o.log_y) - yr.lo) / (yr.hi - yr.lo) * h; }
  bool Usable(double x, double y) const { return hairceres::Usable(x, o.log_x) && hairceres::Usable(y, o.log_y); }
};

Frame FrameOf(const PlotOptions& o, const std::vector<PlotSeries>& series) {
  Frame f;
  f.o = o;
  for (const PlotSeries& s : series) {
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!f.Usable(s.x[i], s.y[i])) continue;
      f.xr.Add(AxisValue(s.x[i], o.log_x));
      f.yr.Add(AxisValue(s.y[i], o.log_y));
    }
  }
  f.xr = Padded(f.xr, o.log_x);
  f.yr = Padded(f.yr, o.log_y);
  // Room for tick labels, axis labels, the title and the legend's row.
  const bool legend = std::any_of(series.begin(), series.end(), [](const PlotSeries& s) { return !s.name.empty(); });
  f.top = (o.title.empty() ? 12 : 28) + (legend ? 16 : 0);
  f.w = o.width - f.left - f.right;
  f.h = o.height - f.top - f.bottom;
  return f;
}

double FromAxis(double a, bool log) { return log ? std::pow(10.0, a) : a; }

void AxesSvg(const Frame& f, std::ostringstream& svg) {
  const PlotOptions& o = f.o;
  if (!o.title.empty()) {
    svg << "<text x=\"" << Fixed(f.left + f.w / 2) << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">"
        << XmlEscape(o.title) << "</text>\n";
  }
  for (double t : AxisTicks(FromAxis(f.xr.lo, o.log_x), FromAxis(f.xr.hi, o.log_x), o.log_x)) {
    const double x = f.px(t);
    svg << "<line x1=\"" << Fixed(x) << "\" y1=\"" << Fixed(f.top) << "\" x2=\"" << Fixed(x) << "\" y2=\""
        << Fixed(f.top + f.h) << "\" stroke=\"#e4e4e4\"/>\n";
    svg << "<text x=\"" << Fixed(x) << "\" y=\"" << Fixed(f.top + f.h + 14) << "\" text-anchor=\"middle\">"
        << XmlEscape(ShortNumber(t)) << "</text>\n";
  }
  for (double t : AxisTicks(FromAxis(f.yr.lo, o.log_y), FromAxis(f.yr.hi, o.log_y), o.log_y)) {
    const double y = f.py(t);
    svg << "<line x1=\"" << Fixed(f.left) << "\" y1=\"" << Fixed(y) << "\" x2=\"" << Fixed(f.left + f.w)
        << "\" y2=\"" << Fixed(y) << "\" stroke=\"#e4e4e4\"/>\n";
    svg << "<text x=\"" << Fixed(f.left - 4) << "\" y=\"" << Fixed(y + 4) << "\" text-anchor=\"end\">"
        << XmlEscape(ShortNumber(t)) << "</text>\n";
  }
  svg << "<rect x=\"" << Fixed(f.left) << "\" y=\"" << Fixed(f.top) << "\" width=\"" << Fixed(f.w) << "\" height=\""
      << Fixed(f.h) << "\" fill=\"none\" stroke=\"#444\"/>\n";
  svg << "<text x=\"" << Fixed(f.left + f.w / 2) << "\" y=\"" << Fixed(o.height - 8) << "\" text-anchor=\"middle\">"
      << XmlEscape(o.x_label) << (o.log_x ? " (log)" : "") << "</text>\n";
  svg << "<text transform=\"translate(12," << Fixed(f.top + f.h / 2) << ") rotate(-90)\" text-anchor=\"middle\">"
      << XmlEscape(o.y_label) << (o.log_y ? " (log)" : "") << "</text>\n";
}

// A polyline per run of usable points.
void LineSvg(const Frame& f, const PlotSeries& s, std::ostringstream& svg) {
  std::string points;
  auto flush = [&] {
    if (!points.empty()) {
      svg << "<polyline fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\"" << Fixed(s.stroke_width) << "\""
          << (s.dashed ? " stroke-dasharray=\"5,3\"" : "") << " points=\"" << points << "\"/>\n";
    }
    points.clear();
  };
  for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
    if (!f.Usable(s.x[i], s.y[i])) {
      flush();
      continue;
    }
    points += (points.empty() ? "" : " ") + Fixed(f.px(s.x[i])) + "," + Fixed(f.py(s.y[i]));
  }
  flush();
}

void MarkersSvg(const Frame& f, const PlotSeries& s, std::ostringstream& svg) {
  for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
    if (!f.Usable(s.x[i], s.y[i])) continue;
    svg << "<circle cx=\"" << Fixed(f.px(s.x[i])) << "\" cy=\"" << Fixed(f.py(s.y[i])) << "\" r=\""
        << Fixed(s.marker_radius) << "\" fill=\"" << s.colour << "\" fill-opacity=\"0.8\"";
    if (i < s.tooltips.size() && !s.tooltips[i].empty()) {
      svg << "><title>" << XmlEscape(s.tooltips[i]) << "</title></circle>\n";
    } else {
      svg << "/>\n";
    }
  }
}

// One row above the plot area, so that it never hides data.
void LegendSvg(const Frame& f, const std::vector<PlotSeries>& series, std::ostringstream& svg) {
  double lx = f.left;
  const double ly = f.top - 8;
  for (const PlotSeries& s : series) {
    if (s.name.empty()) continue;
    svg << "<line x1=\"" << Fixed(lx) << "\" y1=\"" << Fixed(ly - 4) << "\" x2=\"" << Fixed(lx + 18) << "\" y2=\""
        << Fixed(ly - 4) << "\" stroke=\"" << s.colour << "\" stroke-width=\"" << (s.line ? Fixed(s.stroke_width) : "0")
        << "\"" << (s.dashed ? " stroke-dasharray=\"5,3\"" : "") << "/>\n";
    if (s.markers) {
      svg << "<circle cx=\"" << Fixed(lx + 9) << "\" cy=\"" << Fixed(ly - 4) << "\" r=\"3\" fill=\"" << s.colour
          << "\"/>\n";
    }
    svg << "<text x=\"" << Fixed(lx + 22) << "\" y=\"" << Fixed(ly) << "\">" << XmlEscape(s.name) << "</text>\n";
    lx += 34 + 6.2 * double(s.name.size());
  }
}

}  // namespace

std::string SvgPlot::Render() const {
  const Frame f = FrameOf(options_, series_);
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << f.o.width << "\" height=\"" << f.o.height
      << "\" viewBox=\"0 0 " << f.o.width << " " << f.o.height
      << "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">\n";
  svg << "<title>" << XmlEscape(f.o.title) << "</title>\n";
  svg << "<rect x=\"0\" y=\"0\" width=\"" << f.o.width << "\" height=\"" << f.o.height << "\" fill=\"white\"/>\n";
  AxesSvg(f, svg);
  // Series, clipped to the plot area.
  static int clip_counter = 0;  // unique ids when several plots share a page
  const std::string clip = "plotclip" + std::to_string(++clip_counter);
  svg << "<clipPath id=\"" << clip << "\"><rect x=\"" << Fixed(f.left) << "\" y=\"" << Fixed(f.top) << "\" width=\""
      << Fixed(f.w) << "\" height=\"" << Fixed(f.h) << "\"/></clipPath>\n";
  svg << "<g clip-path=\"url(#" << clip << ")\">\n";
  for (const PlotSeries& s : series_) {
    if (s.line) LineSvg(f, s, svg);
    if (s.markers) MarkersSvg(f, s, svg);
  }
  svg << "</g>\n";
  LegendSvg(f, series_, svg);
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace hairceres
