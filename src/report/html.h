// Building blocks of the HTML reports (`hairceres compare`, `hairceres
// sweep`): pages that open from disk with no network, tables, figures, the
// error maps' colour bar.
#pragma once

#include <string>
#include <vector>

namespace hairceres {

// A whole page: doctype, charset, an inline style sheet, `body` as given.
std::string HtmlPage(const std::string& title, const std::string& body);

// Rows of already escaped HTML cells; the first row is the header.
std::string HtmlTable(const std::vector<std::vector<std::string>>& rows, const std::string& css_class = "");

// `text` escaped inside <pre>.
std::string HtmlPre(const std::string& text);

// An image beside the page, with its caption.
std::string ImageFigure(const std::string& src, const std::string& caption);

// One line of a shell command: words quoted where the shell would split or
// expand them.
std::string ShellCommand(const std::vector<std::string>& words);

// A horizontal colour bar for WriteColourMapPng's map (render/colour_map.h),
// as inline SVG.
std::string ColourBarSvg(double max, const std::string& label);

}  // namespace hairceres
