#include "solve/solve_result.h"

#include <cstdio>

#include <glog/logging.h>

namespace hairceres {

void AddNote(std::vector<std::string>* notes, std::string note) {
  LOG(WARNING) << note;
  notes->push_back(std::move(note));
}

void PrintProgress(const char* solver, int iteration, double loss, double seconds) {
  std::fprintf(stderr, "%s iteration %4d  loss %.4e  %7.1f s\n", solver, iteration, loss, seconds);
}

}  // namespace hairceres
