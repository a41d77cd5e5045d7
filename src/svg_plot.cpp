#include "svg_plot.h"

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

std::string SvgPlot::Render() const {
  const PlotOptions& o = options_;
  Range xr, yr;
  for (const PlotSeries& s : series_) {
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!Usable(s.x[i], o.log_x) || !Usable(s.y[i], o.log_y)) continue;
      xr.Add(AxisValue(s.x[i], o.log_x));
      yr.Add(AxisValue(s.y[i], o.log_y));
    }
  }
  xr = Padded(xr, o.log_x);
  yr = Padded(yr, o.log_y);
  // Plot area inside margins for tick labels, axis labels and the title.
  const bool legend = std::any_of(series_.begin(), series_.end(), [](const PlotSeries& s) { return !s.name.empty(); });
  const double left = 64, right = 12, top = (o.title.empty() ? 12 : 28) + (legend ? 16 : 0), bottom = 44;
  const double w = o.width - left - right, h = o.height - top - bottom;
  auto px = [&](double v) { return left + (AxisValue(v, o.log_x) - xr.lo) / (xr.hi - xr.lo) * w; };
  auto py = [&](double v) { return top + h - (AxisValue(v, o.log_y) - yr.lo) / (yr.hi - yr.lo) * h; };
  auto from_axis = [](double a, bool log) { return log ? std::pow(10.0, a) : a; };

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height
      << "\" viewBox=\"0 0 " << o.width << " " << o.height
      << "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">\n";
  svg << "<title>" << XmlEscape(o.title) << "</title>\n";
  svg << "<rect x=\"0\" y=\"0\" width=\"" << o.width << "\" height=\"" << o.height
      << "\" fill=\"white\"/>\n";
  if (!o.title.empty()) {
    svg << "<text x=\"" << Fixed(left + w / 2) << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">"
        << XmlEscape(o.title) << "</text>\n";
  }
  // Grid and ticks.
  const double x_lo = from_axis(xr.lo, o.log_x), x_hi = from_axis(xr.hi, o.log_x);
  const double y_lo = from_axis(yr.lo, o.log_y), y_hi = from_axis(yr.hi, o.log_y);
  for (double t : AxisTicks(x_lo, x_hi, o.log_x)) {
    const double x = px(t);
    svg << "<line x1=\"" << Fixed(x) << "\" y1=\"" << Fixed(top) << "\" x2=\"" << Fixed(x) << "\" y2=\""
        << Fixed(top + h) << "\" stroke=\"#e4e4e4\"/>\n";
    svg << "<text x=\"" << Fixed(x) << "\" y=\"" << Fixed(top + h + 14)
        << "\" text-anchor=\"middle\">" << XmlEscape(ShortNumber(t)) << "</text>\n";
  }
  for (double t : AxisTicks(y_lo, y_hi, o.log_y)) {
    const double y = py(t);
    svg << "<line x1=\"" << Fixed(left) << "\" y1=\"" << Fixed(y) << "\" x2=\"" << Fixed(left + w)
        << "\" y2=\"" << Fixed(y) << "\" stroke=\"#e4e4e4\"/>\n";
    svg << "<text x=\"" << Fixed(left - 4) << "\" y=\"" << Fixed(y + 4) << "\" text-anchor=\"end\">"
        << XmlEscape(ShortNumber(t)) << "</text>\n";
  }
  svg << "<rect x=\"" << Fixed(left) << "\" y=\"" << Fixed(top) << "\" width=\"" << Fixed(w)
      << "\" height=\"" << Fixed(h) << "\" fill=\"none\" stroke=\"#444\"/>\n";
  svg << "<text x=\"" << Fixed(left + w / 2) << "\" y=\"" << Fixed(o.height - 8)
      << "\" text-anchor=\"middle\">" << XmlEscape(o.x_label) << (o.log_x ? " (log)" : "") << "</text>\n";
  svg << "<text transform=\"translate(12," << Fixed(top + h / 2)
      << ") rotate(-90)\" text-anchor=\"middle\">" << XmlEscape(o.y_label) << (o.log_y ? " (log)" : "")
      << "</text>\n";

  // Series, clipped to the plot area.
  static int clip_counter = 0;  // unique ids when several plots share a page
  const std::string clip = "plotclip" + std::to_string(++clip_counter);
  svg << "<clipPath id=\"" << clip << "\"><rect x=\"" << Fixed(left) << "\" y=\"" << Fixed(top)
      << "\" width=\"" << Fixed(w) << "\" height=\"" << Fixed(h) << "\"/></clipPath>\n";
  svg << "<g clip-path=\"url(#" << clip << ")\">\n";
  for (const PlotSeries& s : series_) {
    const size_t n = std::min(s.x.size(), s.y.size());
    if (s.line) {
      // A polyline per run of usable points.
      std::string points;
      auto flush = [&] {
        if (!points.empty()) {
          svg << "<polyline fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\"1.5\""
              << (s.dashed ? " stroke-dasharray=\"5,3\"" : "") << " points=\"" << points << "\"/>\n";
        }
        points.clear();
      };
      for (size_t i = 0; i < n; ++i) {
        if (!Usable(s.x[i], o.log_x) || !Usable(s.y[i], o.log_y)) {
          flush();
          continue;
        }
        points += (points.empty() ? "" : " ") + Fixed(px(s.x[i])) + "," + Fixed(py(s.y[i]));
      }
      flush();
    }
    if (s.markers) {
      for (size_t i = 0; i < n; ++i) {
        if (!Usable(s.x[i], o.log_x) || !Usable(s.y[i], o.log_y)) continue;
        svg << "<circle cx=\"" << Fixed(px(s.x[i])) << "\" cy=\"" << Fixed(py(s.y[i])) << "\" r=\""
            << Fixed(s.marker_radius) << "\" fill=\"" << s.colour << "\" fill-opacity=\"0.8\"";
        if (i < s.tooltips.size() && !s.tooltips[i].empty()) {
          svg << "><title>" << XmlEscape(s.tooltips[i]) << "</title></circle>\n";
        } else {
          svg << "/>\n";
        }
      }
    }
  }
  svg << "</g>\n";

  // Legend: one row above the plot area, so that it never hides data.
  double lx = left;
  for (const PlotSeries& s : series_) {
    if (s.name.empty()) continue;
    const double ly = top - 8;
    svg << "<line x1=\"" << Fixed(lx) << "\" y1=\"" << Fixed(ly - 4) << "\" x2=\"" << Fixed(lx + 18)
        << "\" y2=\"" << Fixed(ly - 4) << "\" stroke=\"" << s.colour << "\" stroke-width=\""
        << (s.line ? "1.5" : "0") << "\"" << (s.dashed ? " stroke-dasharray=\"5,3\"" : "") << "/>\n";
    if (s.markers) {
      svg << "<circle cx=\"" << Fixed(lx + 9) << "\" cy=\"" << Fixed(ly - 4) << "\" r=\"3\" fill=\""
          << s.colour << "\"/>\n";
    }
    svg << "<text x=\"" << Fixed(lx + 22) << "\" y=\"" << Fixed(ly) << "\">" << XmlEscape(s.name)
        << "</text>\n";
    lx += 34 + 6.2 * double(s.name.size());
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace hairceres
