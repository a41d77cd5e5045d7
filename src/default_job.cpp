// The built-in default job and small output helpers shared by the commands.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "cost/parameter_block.h"

namespace hairceres {

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(path + ": cannot write (folder missing or not writable)");
    out << contents;
    if (!out.flush()) {
      out.close();
      fs::remove(tmp);
      throw InputError(path + ": write failed");
    }
  }
  fs::rename(tmp, target);
}

// Until the estimator lands, the default job builds (or loads) the medulla
// profiles of the default experiment and reports the seed truth's BCSDF: its
// parameters and a polar plot of its lobes.
int RunDefaultJob(const std::string& out_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir)) throw InputError(out_dir + ": cannot create output folder");
  const std::string params_path = (fs::path(out_dir) / "seed_truth.json").string();
  WriteFileAtomically(params_path, FurParamsToJson(SeedTruth()).dump(2) + "\n");
  BcsdfCommandOptions o;
  o.params_path = params_path;
  o.theta_i_deg = 20.0;
  o.theta_o_deg = -20.0;  // near the R, TT and TRT centres: all three show
  o.has_theta_i = o.has_theta_o = true;
  o.plot_path = (fs::path(out_dir) / "seed_truth_lobes.png").string();
  const int status = RunBcsdfCommand(o);
  if (status == 0) {
    std::cout << "hairceres: wrote " << params_path << " and " << o.plot_path
              << " (the estimation itself comes with the estimator)\n";
  }
  return status;
}

}  // namespace hairceres
