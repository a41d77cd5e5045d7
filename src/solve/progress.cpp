#include "solve/progress.h"

#include <cstdio>
#include <memory>

namespace hairceres {

std::function<void(double)> PercentProgress(const std::string& label, int step) {
  std::fprintf(stderr, "\r%s:   0%%", label.c_str());
  auto last = std::make_shared<int>(-1);
  return [label, step, last](double f) {
    const int percent = int(100.0 * f);
    if (percent / step == *last / step) return;
    *last = percent;
    std::fprintf(stderr, "\r%s: %3d%%", label.c_str(), percent);
  };
}

}  // namespace hairceres
