// Bad input from the user (a file, a flag, a scene key): a one-line message
// naming it, and exit status 2.
#pragma once

#include <stdexcept>

namespace hairceres {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// True for InputError and the libraries' own bad-input errors (parameter,
// image, scene and groom files): the command line reports them with exit 2.
bool IsBadInput(const std::exception& e);

}  // namespace hairceres
