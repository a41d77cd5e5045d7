// The Pareto front of points in (cost, error), both minimised.
#pragma once

#include <cstddef>
#include <vector>

namespace hairceres {

// Indices of the points not dominated, sorted by cost. Non-finite points are
// never on the front.
std::vector<size_t> ParetoFront(const std::vector<double>& cost, const std::vector<double>& error);

}  // namespace hairceres
