// Cooperative cancellation of long work (the CLI's Ctrl-C: solve/interrupt.h).
// Long loops poll a CancelCheck at a bounded grain (per pixel, per few dozen
// paths, per table node) and stop once it returns true.
#pragma once

#include <functional>
#include <stdexcept>

namespace hairceres {

// Polled from any thread; an empty one never cancels.
using CancelCheck = std::function<bool()>;

inline bool IsCancelled(const CancelCheck& cancelled) { return cancelled && cancelled(); }

// Thrown where cancelled work has nothing worth keeping (an incomplete
// medulla table, the estimate's target render, a subset's traces); the CLI
// reports it and exits 130.
class Interruption : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hairceres
