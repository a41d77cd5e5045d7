// Progress of long renders on stderr, one line rewritten in place.
#pragma once

#include <functional>
#include <string>

namespace hairceres {

// A progress callback (fraction done) that prints "\r<label>: NN%" at every
// `step` percent; prints the 0% line at once.
std::function<void(double)> PercentProgress(const std::string& label, int step);

}  // namespace hairceres
