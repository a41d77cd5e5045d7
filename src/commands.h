// Subcommands of the hairceres CLI. Each returns the process exit status.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace CLI {
class App;
}

namespace hairceres {

// Bad input from the user: a one-line message, exit status 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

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

// Writes `contents` to `path` through a temporary file and a rename, so that a
// reader never sees a half-written file.
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace hairceres
