// Subcommands of the hairceres CLI. Each returns the process exit status.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace CLI {
class App;
class Validator;
}

namespace hairceres {

// Bad input from the user: a one-line message, exit status 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Rejects NaN and infinities, which CLI11's ranges let through (NaN fails
// every comparison). Compose with a range: CLI::PositiveNumber & FiniteNumber().
CLI::Validator FiniteNumber();

struct BcsdfCommandOptions {
  std::string params_path;
  double theta_i_deg = 0.0, theta_o_deg = 0.0, phi_deg = 0.0, h = 0.0;
  bool has_theta_i = false, has_theta_o = false, has_phi = false, has_h = false;
  std::string batch_path;
  std::string plot_path;
};

void AddBcsdfCommand(CLI::App& app, BcsdfCommandOptions* options);
int RunBcsdfCommand(const BcsdfCommandOptions& options);

struct RenderCommandOptions {
  std::string scene_path, params_path, output_path, derivatives_path, stats_path;
  int spp = 16;
  int threads = 0;
  uint64_t seed = 1;
  double exposure = 1.0;
};

void AddRenderCommand(CLI::App& app, RenderCommandOptions* options);
int RunRenderCommand(const RenderCommandOptions& options);

// Throws InputError naming `path` unless a file can be written there (its
// folder exists and takes a new file): checked before any work, so that a bad
// output path fails at once and leaves nothing behind.
void CheckOutputPath(const std::string& path);

// Writes `contents` to `path` through a temporary file and a rename, so that a
// reader never sees a half-written file (render/atomic_file.h).
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace hairceres
