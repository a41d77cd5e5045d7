// Line and scatter plots as standalone SVG text, for the HTML reports: no
// plotting program at run time, and the page stays one file plus images.
#pragma once

#include <string>
#include <vector>

namespace hairceres {

struct PlotSeries {
  std::string name;              // in the legend; empty: not listed
  std::vector<double> x, y;      // non-finite points (and non-positive ones on log axes) are skipped
  std::string colour = "#1f77b4";
  bool line = true;              // joined by a polyline
  bool markers = false;          // a dot per point
  bool dashed = false;
  double marker_radius = 3.0;
  double stroke_width = 1.5;
  std::vector<std::string> tooltips;  // per point, shown on hover (SVG <title>)
};

struct PlotOptions {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  int width = 460, height = 300;
};

// A plot: axes with ticks, the series, a legend. Axes span the data.
class SvgPlot {
 public:
  explicit SvgPlot(PlotOptions options) : options_(std::move(options)) {}
  void Add(PlotSeries series) { series_.push_back(std::move(series)); }
  // The <svg> element (no XML prolog: it is inlined into HTML, and is also a
  // valid .svg file with the namespace it declares).
  std::string Render() const;

 private:
  PlotOptions options_;
  std::vector<PlotSeries> series_;
};

// Text for XML and HTML bodies and attribute values.
std::string XmlEscape(const std::string& text);

// Tick values covering [lo, hi]: 1-2-5 steps (linear) or powers of ten with
// 2 and 5 between them when the range spans few decades (log).
std::vector<double> AxisTicks(double lo, double hi, bool log);

// A short number for labels: 3 significant digits, exponent form when tiny or huge.
std::string ShortNumber(double v);

}  // namespace hairceres
