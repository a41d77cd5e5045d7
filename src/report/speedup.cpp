#include "report/speedup.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glog/logging.h>

namespace hairceres {

std::optional<double> TimeToReach(const MeasuredTrajectory& t, double level) {
  for (size_t i = 0; i < std::min(t.seconds.size(), t.value.size()); ++i) {
    if (t.value[i] <= level) return t.seconds[i];
  }
  return std::nullopt;
}

std::optional<double> Median(std::vector<double> values) {
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

Speedup SpeedupAt(double level, const std::vector<uint64_t>& seeds, const std::vector<MeasuredTrajectory>& adam,
                  const std::vector<MeasuredTrajectory>& lm, double adam_budget) {
  CHECK_EQ(seeds.size(), adam.size());
  CHECK_EQ(seeds.size(), lm.size());
  Speedup s;
  s.level = level;
  std::vector<double> values;
  size_t seeds_at_start = 0;
  for (size_t k = 0; k < seeds.size(); ++k) {
    SeedSpeedup one;
    one.seed = seeds[k];
    one.adam_seconds = TimeToReach(adam[k], level);
    one.lm_seconds = TimeToReach(lm[k], level);
    const bool at_start = one.lm_seconds && *one.lm_seconds <= 0.0;
    if (at_start) {
      ++seeds_at_start;  // both solvers start there: no time to compare
    } else if (one.lm_seconds) {
      one.lower_bound = !one.adam_seconds;
      one.speedup = one.adam_seconds.value_or(adam_budget) / *one.lm_seconds;
    } else if (one.adam_seconds) {
      one.speedup = 0.0;
    }
    if (one.speedup) values.push_back(*one.speedup);
    s.per_seed.push_back(one);
  }
  s.median = Median(values);
  s.at_start = !seeds.empty() && seeds_at_start == seeds.size();
  // A lower bound could raise the median when raising it to infinity does.
  std::vector<double> raised;
  for (const SeedSpeedup& one : s.per_seed) {
    if (one.speedup) raised.push_back(one.lower_bound ? std::numeric_limits<double>::infinity() : *one.speedup);
  }
  s.lower_bound = s.median && Median(raised) != s.median;
  return s;
}

std::vector<double> MedianTrajectory(const std::vector<MeasuredTrajectory>& trajectories,
                                     const std::vector<double>& times) {
  std::vector<double> medians;
  for (double t : times) {
    std::vector<double> now;
    for (const MeasuredTrajectory& m : trajectories) {
      std::optional<double> latest;
      for (size_t i = 0; i < std::min(m.seconds.size(), m.value.size()) && m.seconds[i] <= t; ++i) {
        if (std::isfinite(m.value[i])) latest = m.value[i];
      }
      if (latest) now.push_back(*latest);
    }
    medians.push_back(Median(now).value_or(std::numeric_limits<double>::quiet_NaN()));
  }
  return medians;
}

}  // namespace hairceres
