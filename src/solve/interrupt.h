// Ctrl-C (SIGINT) and SIGTERM while a command runs: the first asks it to stop
// at the next safe point (it keeps every output it finished, writes what it
// has, and exits 130); a second ends the process at once.
#pragma once

#include "render/cancel.h"  // Interruption

namespace hairceres {

inline constexpr int kInterruptedExitStatus = 130;  // 128 + SIGINT, as shells report it

// Installs the handlers for its lifetime (and clears any earlier request).
class InterruptHandler {
 public:
  InterruptHandler();
  ~InterruptHandler();
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;

 private:
  void (*previous_int_)(int);
  void (*previous_term_)(int);
};

// True once a stop was requested. Safe from any thread; cheap enough to poll
// every few dozen paths. Long phases poll it (render/cancel.h) and throw
// Interruption where what they did is incomplete; a caller that has something
// to keep (the solvers' best estimate so far) catches it.
bool Interrupted();

}  // namespace hairceres
