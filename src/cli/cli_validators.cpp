#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"

namespace hairceres {

CLI::Validator FiniteNumber() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value)) return "not a number: " + text;
        return std::isfinite(value) ? std::string() : "must be finite, got " + text;
      },
      "FINITE");
}

}  // namespace hairceres
