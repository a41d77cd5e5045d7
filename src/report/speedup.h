// What LM buys in time: at a fixed level of a measure (the probe loss, or the
// parameter RMS error), how much sooner LM's estimates reach it than Adam's,
// per seed and as the median over seeds. A level that Adam never reaches
// within its budget gives budget / t_LM: a lower bound on the speed-up.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

namespace hairceres {

// A measure of a run's estimates against the time each became available.
struct MeasuredTrajectory {
  std::vector<double> seconds, value;
};

// The first time the measure is at most `level`.
std::optional<double> TimeToReach(const MeasuredTrajectory& t, double level);

struct SeedSpeedup {
  uint64_t seed = 0;
  std::optional<double> adam_seconds, lm_seconds;  // null: never reached
  // Adam's time over LM's, or budget / LM's time (lower_bound) when Adam
  // never got there; 0 when LM never got there (LM bought nothing); null when
  // neither did, or when both were there at 0 s (the start is at the level:
  // there is no time to compare).
  std::optional<double> speedup;
  bool lower_bound = false;
};

struct Speedup {
  double level = 0.0;
  std::vector<SeedSpeedup> per_seed;
  std::optional<double> median;  // over the seeds with a speed-up
  // The true median may be larger: a lower bound among the speed-ups could
  // raise it.
  bool lower_bound = false;
  // Every seed's start is at the level already (Adam ended no better than
  // where it began): no speed-up exists.
  bool at_start = false;
};

// `adam` and `lm` hold one trajectory per seed, in the order of `seeds`.
Speedup SpeedupAt(double level, const std::vector<uint64_t>& seeds, const std::vector<MeasuredTrajectory>& adam,
                  const std::vector<MeasuredTrajectory>& lm, double adam_budget);

// The median (the mean of the two middle values for an even count); null
// for none.
std::optional<double> Median(std::vector<double> values);

// At each of `times`, the median over the trajectories of the measure of
// their latest estimate by then (trajectories with none yet are left out).
std::vector<double> MedianTrajectory(const std::vector<MeasuredTrajectory>& trajectories,
                                     const std::vector<double>& times);

}  // namespace hairceres
