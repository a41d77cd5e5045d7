// The estimator's command-line flags (CLI11), bound to the typed options of
// src/solve/options.h. LM's flags start with --lm-, Adam's with --adam-.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "solve/options.h"
#include "solve/probe.h"

namespace hairceres {

// The experiment's flags alone: scene, target, start, truth, fix, threads,
// target paths, defensive share, memory limit.
void AddExperimentFlags(CLI::App& app, ExperimentOptions* options);

// --memory-limit SIZE (in bytes into *bytes; also part of the experiment's flags).
CLI::Option* AddMemoryLimitFlag(CLI::App& app, uint64_t* bytes);

// Every flag of an estimate, with the renamed ones (see CheckRenamedFlags).
void AddEstimateFlags(CLI::App& app, EstimateOptions* options);

// Adds --probe-pixels, --probe-spp and --probe-seed (compare, sweep, probe).
void AddProbeFlags(CLI::App& app, ProbeOptions* probe);

// Throws InputError naming the new name when `app` or one of its parsed
// subcommands got a flag by its former name (e.g. --batch: --adam-batch).
void CheckRenamedFlags(const CLI::App& app);

// The names of the solvers and of LM's pixel samplings.
const std::map<std::string, Solver>& SolverNames();
const std::map<std::string, PixelSampling>& SamplingNames();

// A comma-separated list of names (one name: a list of one), each stored as
// its enum; anything else fails the parse naming the choices.
template <typename Enum>
CLI::Option* AddEnumListOption(CLI::App& app, const std::string& flag, std::vector<Enum>* values,
                               const std::map<std::string, Enum>& names, const std::string& help) {
  std::vector<std::string> keys;
  for (const auto& entry : names) keys.push_back(entry.first);
  return app
      .add_option_function<std::vector<std::string>>(
          flag,
          [values, names](const std::vector<std::string>& given) {
            values->clear();
            for (const std::string& name : given) values->push_back(names.at(name));
          },
          help)
      ->delimiter(',')
      ->check(CLI::IsMember(keys).description(""))
      ->type_name(CLI::detail::join(keys, "|"));
}

// One name, stored as its enum.
template <typename Enum>
CLI::Option* AddEnumOption(CLI::App& app, const std::string& flag, Enum* value,
                           const std::map<std::string, Enum>& names, const std::string& help) {
  std::vector<std::string> keys;
  for (const auto& entry : names) keys.push_back(entry.first);
  return app
      .add_option_function<std::string>(flag, [value, names](const std::string& name) { *value = names.at(name); },
                                        help)
      ->check(CLI::IsMember(keys).description(""))
      ->type_name(CLI::detail::join(keys, "|"));
}

}  // namespace hairceres
