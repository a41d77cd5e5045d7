#include <algorithm>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.h"

namespace hairceres {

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

ReportCommandLines ReportCommands(const CLI::App& command, const std::vector<std::string>& own) {
  ReportCommandLines lines;
  lines.command_words = {"hairceres", command.get_name()};
  const std::vector<std::string> given = GivenArguments(command, {});
  lines.command_words.insert(lines.command_words.end(), given.begin(), given.end());
  lines.run_arguments = GivenArguments(command, own);
  return lines;
}

}  // namespace hairceres
