#include "report/trajectory.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace hairceres {

std::vector<Solution> Trajectory::Points() const {
  std::vector<Solution> points;
  for (size_t i = 0; i < params.size(); ++i) points.push_back({params[i], exposure[i]});
  return points;
}

Trajectory TrajectoryOf(const RunRecord& run) {
  Trajectory t;
  t.seconds.push_back(0.0);
  t.params.push_back(run.init);
  t.exposure.push_back(run.history.empty() ? Exposures{} : run.history.front().exposure);
  for (size_t k = 0; k + 1 < run.history.size(); ++k) {
    t.seconds.push_back(run.history[k].seconds);
    t.params.push_back(run.history[k + 1].params);
    t.exposure.push_back(run.history[k + 1].exposure);
  }
  t.seconds.push_back(run.wall_seconds);
  t.params.push_back(run.params);
  t.exposure.push_back(run.exposure);
  return t;
}

Trajectory Thinned(const Trajectory& t, int count) {
  const size_t n = t.seconds.size();
  if (n <= size_t(std::max(count, 2))) return t;
  std::set<size_t> keep = {0, n - 1};
  const double end = t.seconds.back();
  const double first = std::max(1e-3, t.seconds[1]);
  for (int i = 0; i < count / 2; ++i) {
    const double f = double(i) / (count / 2 - 1 + 1e-9);
    for (double target : {f * end, first * std::pow(end / first, f)}) {
      const size_t at = std::lower_bound(t.seconds.begin(), t.seconds.end(), target) - t.seconds.begin();
      keep.insert(std::min(at, n - 1));
    }
  }
  Trajectory out;
  for (size_t i : keep) {
    out.seconds.push_back(t.seconds[i]);
    out.params.push_back(t.params[i]);
    out.exposure.push_back(t.exposure[i]);
  }
  return out;
}

MeasuredTrajectory LossOf(const Trajectory& t) { return {t.seconds, t.loss}; }

MeasuredTrajectory ParamErrorOf(const Trajectory& t, const FurParams<double>& truth,
                                const std::vector<std::string>& not_estimated) {
  MeasuredTrajectory m;
  m.seconds = t.seconds;
  for (const FurParams<double>& p : t.params) m.value.push_back(ParamRmsError(p, truth, not_estimated));
  return m;
}

}  // namespace hairceres
