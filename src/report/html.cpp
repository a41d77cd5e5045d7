#include "report/html.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string_view>

#include "render/colour_map.h"
#include "report/svg_plot.h"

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

std::string ImageFigure(const std::string& src, const std::string& caption) {
  return "<figure><img src=\"" + XmlEscape(src) + "\" alt=\"" + XmlEscape(caption) + "\"><figcaption>" +
         XmlEscape(caption) + "</figcaption></figure>\n";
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

}  // namespace hairceres
