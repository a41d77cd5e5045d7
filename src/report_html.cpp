#include "report_html.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <glog/logging.h>

#include "svg_plot.h"
#include "cost/parameter_block.h"

namespace hairceres {

std::string HtmlPage(const std::string& title, const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         XmlEscape(title) +
         "</title>\n<style>\n"
         "body { font-family: sans-serif; margin: 1.5em; max-width: 1500px; color: #222; }\n"
         "table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 13px; }\n"
         "th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }\n"
         "th { background: #f2f2f2; } td:first-child, th:first-child { text-align: left; }\n"
         "tr.front td { background: #eef6ee; }\n"
         "pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; font-size: 12px; }\n"
         "figure { display: inline-block; margin: 0.3em; vertical-align: top; text-align: center; }\n"
         "figure img { width: 256px; image-rendering: pixelated; border: 1px solid #ccc; }\n"
         "figcaption { font-size: 12px; }\n"
         ".plots svg { margin: 0.2em; vertical-align: top; }\n"
         "</style>\n</head>\n<body>\n" +
         body + "</body>\n</html>\n";
}

std::string HtmlTable(const std::vector<std::vector<std::string>>& rows, const std::string& css_class) {
  std::ostringstream html;
  html << "<table" << (css_class.empty() ? "" : " class=\"" + css_class + "\"") << ">\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    const char* cell = r == 0 ? "th" : "td";
    html << "<tr>";
    for (const std::string& c : rows[r]) html << "<" << cell << ">" << c << "</" << cell << ">";
    html << "</tr>\n";
  }
  html << "</table>\n";
  return html.str();
}

std::string HtmlPre(const std::string& text) { return "<pre>" + XmlEscape(text) + "</pre>\n"; }

std::string ShellCommand(const std::vector<std::string>& words) {
  std::string line;
  for (const std::string& w : words) {
    const bool plain = !w.empty() && std::all_of(w.begin(), w.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("-_./,=:+%@").find(c) != std::string_view::npos;
    });
    std::string quoted = "'";
    for (char c : w) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    quoted += "'";
    line += (line.empty() ? "" : " ") + (plain ? w : quoted);
  }
  return line;
}

std::vector<std::string> GivenArguments(const CLI::App& app, const std::vector<std::string>& skip) {
  std::vector<std::string> words;
  for (const CLI::Option* opt : app.get_options()) {
    if (opt->count() == 0) continue;
    const std::string name = opt->get_name();
    if (name.empty() || std::find(skip.begin(), skip.end(), name) != skip.end()) continue;
    words.push_back(name);
    if (opt->get_items_expected_max() == 0) continue;  // a flag
    std::string value;
    for (const std::string& r : opt->results()) value += (value.empty() ? "" : ",") + r;
    words.push_back(value);
  }
  return words;
}

std::vector<double> RelativeErrorMap(const Image& image, const Image& target) {
  CHECK_EQ(image.pixels.size(), target.pixels.size());
  std::vector<double> map(target.pixels.size());
  for (size_t k = 0; k < map.size(); ++k) {
    const double t = target.pixels[k];
    map[k] = std::abs(double(image.pixels[k]) - t) / std::sqrt(t * t + 0.01);
  }
  return map;
}

std::array<double, 3> ColourMap(double t) {
  // Viridis at nine stops, linearly interpolated.
  static constexpr double kStops[9][3] = {
      {0.267, 0.005, 0.329}, {0.283, 0.141, 0.458}, {0.254, 0.265, 0.530},
      {0.207, 0.372, 0.553}, {0.164, 0.471, 0.558}, {0.128, 0.567, 0.551},
      {0.135, 0.659, 0.518}, {0.478, 0.821, 0.318}, {0.993, 0.906, 0.144}};
  t = std::clamp(std::isfinite(t) ? t : 1.0, 0.0, 1.0) * 8.0;
  const int i = std::min(7, int(t));
  const double f = t - i;
  return {kStops[i][0] + f * (kStops[i + 1][0] - kStops[i][0]),
          kStops[i][1] + f * (kStops[i + 1][1] - kStops[i][1]),
          kStops[i][2] + f * (kStops[i + 1][2] - kStops[i][2])};
}

void WriteColourMapPng(const std::string& path, const std::vector<double>& values, int width,
                       int height, double max) {
  CHECK_EQ(values.size(), size_t(width) * height);
  Image image(width, height, {"R", "G", "B"});
  // WriteImage applies the sRGB curve to colour channels: store linear values
  // that it maps back to the map's sRGB colours.
  auto linear = [](double s) { return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4); };
  for (size_t k = 0; k < values.size(); ++k) {
    const auto c = ColourMap(max > 0.0 ? values[k] / max : 0.0);
    for (int ch = 0; ch < 3; ++ch) image.pixels[k * 3 + ch] = float(linear(c[ch]));
  }
  WriteImage(path, image);
}

std::string ColourBarSvg(double max, const std::string& label) {
  std::ostringstream svg;
  const int w = 256, bar = 14;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w + 60 << "\" height=\"46\" "
      << "font-family=\"sans-serif\" font-size=\"11\">\n<defs><linearGradient id=\"colourbar\">";
  for (int i = 0; i <= 8; ++i) {
    const auto c = ColourMap(i / 8.0);
    char colour[8];
    std::snprintf(colour, sizeof colour, "#%02x%02x%02x", int(std::lround(255 * c[0])),
                  int(std::lround(255 * c[1])), int(std::lround(255 * c[2])));
    svg << "<stop offset=\"" << i / 8.0 << "\" stop-color=\"" << colour << "\"/>";
  }
  svg << "</linearGradient></defs>\n<rect x=\"10\" y=\"4\" width=\"" << w << "\" height=\"" << bar
      << "\" fill=\"url(#colourbar)\" stroke=\"#444\"/>\n";
  for (int i = 0; i <= 4; ++i) {
    svg << "<text x=\"" << 10 + w * i / 4 << "\" y=\"" << bar + 18 << "\" text-anchor=\"middle\">"
        << XmlEscape(ShortNumber(max * i / 4.0)) << (i == 4 ? "+" : "") << "</text>\n";
  }
  svg << "<text x=\"10\" y=\"44\">" << XmlEscape(label) << "</text>\n</svg>\n";
  return svg.str();
}

EstimateRun LoadEstimateRun(const std::string& folder) {
  EstimateRun run;
  const std::string result_path = folder + "/result.json";
  std::ifstream result(result_path);
  if (!result) throw std::runtime_error(result_path + ": missing");
  try {
    run.result = nlohmann::json::parse(result);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(result_path + ": " + e.what());
  }
  const std::string history_path = folder + "/history.csv";
  std::ifstream history(history_path);
  if (!history) throw std::runtime_error(history_path + ": missing");
  std::string line;
  std::getline(history, line);  // header
  while (std::getline(history, line)) {
    std::vector<double> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(std::strtod(cell.c_str(), nullptr));
    if (cells.size() != 2 + kNumFurParams) throw std::runtime_error(history_path + ": malformed row");
    run.history.push_back({cells[0], cells[1], FurParams<double>::FromArray(cells.data() + 2)});
  }
  return run;
}

std::vector<std::string> NotEstimated(const nlohmann::json& result) {
  std::vector<std::string> names = result["settings"].value("fixed", std::vector<std::string>{});
  for (const std::string& n : result.value("frozen_by_effects", std::vector<std::string>{})) names.push_back(n);
  return names;
}

double ParamRmsError(const nlohmann::json& result) {
  if (!result.contains("truth") || !result["truth"].is_object()) return -1.0;
  const std::vector<std::string> fixed = NotEstimated(result);
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < kNumFurParams; ++i) {
    const std::string name(kFurParamNames[i]);
    if (std::find(fixed.begin(), fixed.end(), name) != fixed.end()) continue;
    const double d = (result["params"][name].get<double>() - result["truth"][name].get<double>()) /
                     kFurParamBounds[i].range();
    sum += d * d;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

std::vector<size_t> ParetoFront(const std::vector<double>& cost, const std::vector<double>& error) {
  std::vector<size_t> order;
  for (size_t i = 0; i < std::min(cost.size(), error.size()); ++i) {
    if (std::isfinite(cost[i]) && std::isfinite(error[i])) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return cost[a] != cost[b] ? cost[a] < cost[b] : error[a] < error[b];
  });
  // Sweeping by cost, a point is on the front when it beats every cheaper one.
  std::vector<size_t> front;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i : order) {
    if (error[i] < best) {
      front.push_back(i);
      best = error[i];
    }
  }
  return front;
}

}  // namespace hairceres
