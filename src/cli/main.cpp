// hairceres: recovers the parameters of Yan's double-cylinder fur model from
// images by differentiable path tracing.
#include <iostream>

#include <CLI/CLI.hpp>
#include <glog/logging.h>

#include "commands.h"
#include "estimate_flags.h"
#include "solve/input_error.h"
#include "solve/interrupt.h"

namespace {

// The subcommands' options, bound to their flags.
struct Commands {
  hairceres::EstimateOptions estimate;
  hairceres::BcsdfCommandOptions bcsdf;
  hairceres::RenderCommandOptions render;
  hairceres::CompareOptions compare;
  hairceres::SweepOptions sweep;
  hairceres::ProbeCommandOptions probe;
  hairceres::FisherCommandOptions fisher;
  hairceres::SuiteOptions suite;
  const CLI::App* suite_app = nullptr;
  const CLI::App* compare_app = nullptr;
  const CLI::App* sweep_app = nullptr;
};

void AddCommands(CLI::App& app, Commands* c) {
  app.require_subcommand(0, 1);
  // Without a subcommand hairceres estimates: the default experiment unless
  // a scene is given.
  hairceres::AddEstimateFlags(app, &c->estimate);
  hairceres::AddBcsdfCommand(app, &c->bcsdf);
  hairceres::AddRenderCommand(app, &c->render);
  c->compare_app = hairceres::AddCompareCommand(app, &c->compare);
  c->sweep_app = hairceres::AddSweepCommand(app, &c->sweep);
  hairceres::AddProbeCommand(app, &c->probe);
  hairceres::AddFisherCommand(app, &c->fisher);
  c->suite_app = hairceres::AddSuiteCommand(app, &c->suite);
}

int Run(const CLI::App& app, const Commands& c) {
  hairceres::CheckRenamedFlags(app);
  if (app.got_subcommand("bcsdf")) return hairceres::RunBcsdfCommand(c.bcsdf);
  if (app.got_subcommand("render")) return hairceres::RunRenderCommand(c.render);
  if (app.got_subcommand("compare")) return hairceres::RunCompareCommand(c.compare, *c.compare_app);
  if (app.got_subcommand("sweep")) return hairceres::RunSweepCommand(c.sweep, *c.sweep_app);
  if (app.got_subcommand("probe")) return hairceres::RunProbeCommand(c.probe);
  if (app.got_subcommand("fisher")) return hairceres::RunFisherCommand(c.fisher);
  if (app.got_subcommand("suite")) return hairceres::RunSuiteCommand(c.suite, *c.suite_app);
  return hairceres::RunEstimateCommand(c.estimate);
}

}  // namespace

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::WARNING;

  CLI::App app{"hairceres: fur appearance from images (Yan's double-cylinder model)"};
  Commands commands;
  AddCommands(app, &commands);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Log progress details");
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
    return Run(app, commands);
  } catch (const hairceres::Interruption& e) {
    std::cerr << "hairceres: " << e.what() << "; nothing written\n";
    return hairceres::kInterruptedExitStatus;
  } catch (const std::exception& e) {
    // Bad input (exit 2) names its file or parameter; anything else is ours (exit 1).
    const bool bad_input = hairceres::IsBadInput(e);
    std::cerr << "hairceres: " << (bad_input ? "" : "error: ") << e.what() << "\n";
    return bad_input ? 2 : 1;
  }
}
