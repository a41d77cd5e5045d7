// An estimate's path through parameter space against wall time, from its run
// record, for the reports' "time to reach a loss".
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "report/speedup.h"
#include "solve/probe.h"
#include "solve/run_record.h"

namespace hairceres {

// The estimates of a run in the order they became available: the initial
// values at 0 s, after each logged iteration the next row's parameters (a
// row holds the iterate the iteration started from, stamped when it ended),
// and the run's result at its wall time.
struct Trajectory {
  std::vector<double> seconds;
  std::vector<FurParams<double>> params;
  std::vector<Exposures> exposure;  // per point, per view (empty: the start's)
  std::vector<double> loss;  // probe losses, once measured

  // The points as the probe measures them.
  std::vector<Solution> Points() const;
};

Trajectory TrajectoryOf(const RunRecord& run);

// About `count` of the trajectory's points, half evenly spaced in time and
// half in log time (the plots' axis), always the first and the last.
Trajectory Thinned(const Trajectory& t, int count);

// The probe loss against time (once measured).
MeasuredTrajectory LossOf(const Trajectory& t);

// The RMS over the free parameters (all but `not_estimated`) of |estimate -
// truth| / range against time.
MeasuredTrajectory ParamErrorOf(const Trajectory& t, const FurParams<double>& truth,
                                const std::vector<std::string>& not_estimated);

}  // namespace hairceres
