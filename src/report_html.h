// Building blocks of the HTML reports (`hairceres compare`, `hairceres
// sweep`): pages that open from disk with no network, tables, relative error
// maps with their colour bar, and reading back an estimate's output folder.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/fur_params.h"
#include "render/image_io.h"

namespace CLI {
class App;
}

namespace hairceres {

// A whole page: doctype, charset, an inline style sheet, `body` as given.
std::string HtmlPage(const std::string& title, const std::string& body);

// Rows of already escaped HTML cells; the first row is the header.
std::string HtmlTable(const std::vector<std::vector<std::string>>& rows,
                      const std::string& css_class = "");

// `text` escaped inside <pre>.
std::string HtmlPre(const std::string& text);

// One line of a shell command: words quoted where the shell would split or
// expand them.
std::string ShellCommand(const std::vector<std::string>& words);

// The options given on `app`'s command line, as words ("--name", value...),
// leaving out those named in `skip` (e.g. "--out"): with the same program and
// subcommand they reproduce the run.
std::vector<std::string> GivenArguments(const CLI::App& app, const std::vector<std::string>& skip);

// Per-pixel relative error |I - I_target| / sqrt(I_target^2 + 0.01), the
// square root of image_rel_mse's term; images of equal size.
std::vector<double> RelativeErrorMap(const Image& image, const Image& target);

// Writes `values` (width x height) as a colour-mapped PNG, 0 .. max to the
// map's ends (values above max saturate).
void WriteColourMapPng(const std::string& path, const std::vector<double>& values, int width,
                       int height, double max);

// A horizontal colour bar for WriteColourMapPng's map, as inline SVG.
std::string ColourBarSvg(double max, const std::string& label);

// The map itself (viridis, sRGB components in [0, 1]) at t in [0, 1].
std::array<double, 3> ColourMap(double t);

// An estimate's output folder read back: result.json and history.csv.
struct HistoryRow {
  double seconds = 0.0;
  double loss = 0.0;
  FurParams<double> params;
};
struct EstimateRun {
  nlohmann::json result;
  std::vector<HistoryRow> history;
};
// Throws std::runtime_error naming the file if either is missing or malformed.
EstimateRun LoadEstimateRun(const std::string& folder);

// The parameters a run did not estimate: --fix and those no simulated effect
// shows (result.json "settings.fixed" and "frozen_by_effects").
std::vector<std::string> NotEstimated(const nlohmann::json& result);

// Free parameters' errors against the truth, as fractions of their bound
// ranges: the root mean square, or -1 without a truth.
double ParamRmsError(const nlohmann::json& result);

// Indices of the points not dominated in (cost, error), both minimised;
// sorted by cost. Non-finite points are never on the front.
std::vector<size_t> ParetoFront(const std::vector<double>& cost, const std::vector<double>& error);

}  // namespace hairceres
