// What a solver returns: its estimate and the trace of how it got there.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "render/fur_params.h"
#include "solve/exposure.h"

namespace hairceres {

// An estimate: the ten parameters and each view's exposure.
struct Solution {
  FurParams<double> params;
  Exposures exposure;  // per view; empty: the experiment's start exposures
};

// One logged iteration: when it ended (seconds since the solve began), the
// solver's own loss, and the iterate it started from (with its exposures).
struct HistoryRow {
  double seconds = 0.0;
  double loss = 0.0;
  FurParams<double> params;
  Exposures exposure;  // per view
};

struct SolveResult {
  FurParams<double> params;
  Exposures exposure;  // per view
  // The sd of the iterates the estimate averages (LM's tail, TailScatter):
  // the estimator's own scatter, which the images' uncertainty does not
  // hold. Null where not measured (fixed, fewer than two iterates, Adam, a
  // refined estimate).
  std::array<std::optional<double>, kNumFurParams> scatter;
  std::vector<HistoryRow> history;
  int iterations = 0;
  double wall_seconds = 0.0;
  bool interrupted = false;
  std::vector<std::string> notes;  // also logged as they happen
};

// Appends a note and logs it as a warning.
void AddNote(std::vector<std::string>* notes, std::string note);

// "lm iteration   12  loss 1.2345e-03     30.1 s" on stderr.
void PrintProgress(const char* solver, int iteration, double loss, double seconds);

}  // namespace hairceres
