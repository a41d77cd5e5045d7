#include "report/pareto.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hairceres {

std::vector<size_t> ParetoFront(const std::vector<double>& cost, const std::vector<double>& error) {
  std::vector<size_t> order;
  for (size_t i = 0; i < std::min(cost.size(), error.size()); ++i) {
    if (std::isfinite(cost[i]) && std::isfinite(error[i])) order.push_back(i);
  }
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return cost[a] != cost[b] ? cost[a] < cost[b] : error[a] < error[b]; });
  // Sweeping by cost, a point is on the front when it beats every cheaper one.
  std::vector<size_t> front;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i : order) {
    if (error[i] < best) {
      front.push_back(i);
      best = error[i];
    }
  }
  return front;
}

}  // namespace hairceres
