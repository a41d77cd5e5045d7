// An estimate's path through parameter space against wall time, from its run
// record, for the reports' "time to reach a loss".
#pragma once

#include <optional>
#include <vector>

#include "solve/run_record.h"

namespace hairceres {

// The estimates of a run in the order they became available: the initial
// values at 0 s, after each logged iteration the next row's parameters (a
// row holds the iterate the iteration started from, stamped when it ended),
// and the run's result at its wall time.
struct Trajectory {
  std::vector<double> seconds;
  std::vector<FurParams<double>> params;
  std::vector<double> loss;  // probe losses, once measured
};

Trajectory TrajectoryOf(const RunRecord& run);

// About `count` of the trajectory's points, half evenly spaced in time and
// half in log time (the plots' axis), always the first and the last.
Trajectory Thinned(const Trajectory& t, int count);

// The first time the trajectory's probe loss is at most `level`.
std::optional<double> TimeToLoss(const Trajectory& t, double level);

}  // namespace hairceres
