#include <filesystem>

#include "commands.h"
#include "solve/estimate.h"
#include "solve/interrupt.h"
#include "solve/memory_budget.h"
#include "solve/output_files.h"

namespace hairceres {

int RunEstimateCommand(const EstimateOptions& o) {
  const bool out_dir_existed = CreateOutputFolder(o.out_dir);
  // Ctrl-C from here on keeps the best estimate so far (or, during the target
  // render, leaves nothing).
  const InterruptHandler interrupt_handler;
  // Fail now, not after the estimate, if the folder is not writable.
  CheckOutputPath((std::filesystem::path(o.out_dir) / "result.json").string());
  // Settings that cannot fit are refused before the targets are rendered.
  const Experiment e = SetUpExperimentIn(o.experiment, o.out_dir, out_dir_existed,
                                         [&](const Experiment& set_up) { CheckEstimateMemory(set_up, o); });
  PrintExperiment(e);
  return Estimate(e, o).interrupted ? kInterruptedExitStatus : 0;
}

}  // namespace hairceres
