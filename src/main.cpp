// hairceres: recovers the parameters of Yan's double-cylinder fur model from
// images by differentiable path tracing.
#include <iostream>

#include <CLI/CLI.hpp>
#include <glog/logging.h>

#include "commands.h"
#include "estimate.h"
#include "interrupt.h"
#include "reports.h"
#include "cost/parameter_block.h"
#include "render/image_io.h"
#include "render/scene.h"

namespace {

bool IsBadInput(const std::exception& e) {
  using namespace hairceres;
  return dynamic_cast<const InputError*>(&e) || dynamic_cast<const ParamError*>(&e) ||
         dynamic_cast<const ImageError*>(&e) || dynamic_cast<const SceneError*>(&e) ||
         dynamic_cast<const GroomError*>(&e);
}

}  // namespace

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::WARNING;

  CLI::App app{"hairceres: fur appearance from images (Yan's double-cylinder model)"};
  app.require_subcommand(0, 1);
  // Without a subcommand hairceres estimates: the default experiment unless a
  // scene is given.
  hairceres::EstimateOptions estimate_options;
  hairceres::AddEstimateOptions(app, &estimate_options);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Log progress details");

  hairceres::BcsdfCommandOptions bcsdf_options;
  hairceres::AddBcsdfCommand(app, &bcsdf_options);
  hairceres::RenderCommandOptions render_options;
  hairceres::AddRenderCommand(app, &render_options);
  hairceres::CompareOptions compare_options;
  const CLI::App* compare = hairceres::AddCompareCommand(app, &compare_options);
  hairceres::SweepOptions sweep_options;
  const CLI::App* sweep = hairceres::AddSweepCommand(app, &sweep_options);
  hairceres::ProbeCommandOptions probe_options;
  hairceres::AddProbeCommand(app, &probe_options);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "hairceres: " << e.what() << "\n" << app.help();
    return 2;
  }
  if (verbose) {
    FLAGS_minloglevel = google::INFO;
    FLAGS_v = 1;
  }

  try {
    if (app.got_subcommand("bcsdf")) return hairceres::RunBcsdfCommand(bcsdf_options);
    if (app.got_subcommand("render")) return hairceres::RunRenderCommand(render_options);
    if (app.got_subcommand("compare")) return hairceres::RunCompareCommand(compare_options, *compare);
    if (app.got_subcommand("sweep")) return hairceres::RunSweepCommand(sweep_options, *sweep);
    if (app.got_subcommand("probe")) return hairceres::RunProbeCommand(probe_options);
    return hairceres::RunEstimate(estimate_options);
  } catch (const hairceres::Interruption& e) {
    std::cerr << "hairceres: " << e.what() << "; nothing written\n";
    return hairceres::kInterruptedExitStatus;
  } catch (const std::exception& e) {
    // Bad input (exit 2) names its file or parameter; anything else is ours (exit 1).
    const bool bad_input = IsBadInput(e);
    std::cerr << "hairceres: " << (bad_input ? "" : "error: ") << e.what() << "\n";
    return bad_input ? 2 : 1;
  }
}
