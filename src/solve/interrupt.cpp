#include "solve/interrupt.h"

#include <atomic>
#include <csignal>
#include <cstdlib>

namespace hairceres {
namespace {

std::atomic<int> g_interrupts{0};

void OnInterrupt(int) {
  if (g_interrupts.fetch_add(1) >= 1) std::_Exit(kInterruptedExitStatus);  // a second Ctrl-C: leave now
}

void (*Restorable(void (*handler)(int)))(int) { return handler == SIG_ERR ? SIG_DFL : handler; }

}  // namespace

InterruptHandler::InterruptHandler() {
  g_interrupts = 0;
  previous_int_ = Restorable(std::signal(SIGINT, OnInterrupt));
  previous_term_ = Restorable(std::signal(SIGTERM, OnInterrupt));
}

InterruptHandler::~InterruptHandler() {
  std::signal(SIGINT, previous_int_);
  std::signal(SIGTERM, previous_term_);
}

bool Interrupted() { return g_interrupts.load() > 0; }

}  // namespace hairceres
