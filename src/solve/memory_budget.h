// The memory a command will need, estimated from its settings before any
// heavy work, and checked against the memory the process may use: a setting
// that would not fit is refused (InputError, exit 2) with one line naming the
// flags, the estimate and the limit. docs/memory.md has the formula and the
// measurements behind its constants.
//
// The estimate is the memory resident when it is made (the program, the
// scene and its BVH, the medulla tables, the covered pixels), plus what is
// kept through the whole command (the targets), plus the largest of its
// phases, which run one after another: the target render, each solver's
// iteration (its path records and its Ceres problem), the final renders, the
// uncertainty, the probe. What a path record takes per path depends on the
// scene (depth, lights, shadow rays), so it is measured by a pilot trace of a
// few covered pixels rather than assumed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "render/path_tracer.h"
#include "solve/experiment.h"
#include "solve/fisher.h"
#include "solve/options.h"
#include "solve/probe.h"

namespace hairceres {

// What one traced path takes in a PathRecord, from a pilot trace.
struct PathFootprint {
  double bytes_per_path = 0.0;      // mean over the pilot's pixels: a subset of many pixels
  double max_bytes_per_path = 0.0;  // the pilot's largest pixel: what one pixel's record may take
  int pixels = 0;                   // pilot pixels (times points) traced
  int paths_per_pixel = 0;
};

// Traces `paths_per_pixel` paths at up to `max_pixels` of `pixels` (spread
// evenly over the list) at each of `at`, in parallel; a few milliseconds.
PathFootprint MeasurePathFootprint(const std::vector<const PathTracer*>& tracers, const std::vector<PixelRef>& pixels,
                                   const std::vector<FurParams<double>>& at, int threads, int max_pixels = 32,
                                   int paths_per_pixel = 32);

// What a command's memory estimate knows of its experiment.
struct MemoryModel {
  PathFootprint paths;
  int threads = 1;                  // threads tracing at once (at most the cores: TBB's default limit)
  size_t covered = 0;               // covered pixels, all views
  std::vector<size_t> view_pixels;  // pixels of each view
  bool renders_target = false;      // some view's target is rendered (cached or not)
  double resident = 0.0;            // bytes resident when the model was made
};

// The pilot at the start (and the truth, if known) over the covered pixels.
// Call it from SetUpExperiment's check (before the targets).
MemoryModel ModelOf(const Experiment& e, const ExperimentOptions& options);

struct MemoryItem {
  std::string what;  // names the flags: "--lm-pixels 128 x 1280 paths (--lm-spp 1024 + --lm-deriv-spp 256)"
  double bytes = 0.0;
};

// Items resident together; a command's phases run one after another.
struct MemoryPhase {
  std::string name;  // "LM outer iteration"
  std::vector<MemoryItem> items;
  double Bytes() const;
  const MemoryItem& Largest() const;
};

struct MemoryEstimate {
  double base = 0.0;              // resident when estimated
  std::vector<MemoryItem> kept;   // held through every phase
  std::vector<MemoryPhase> phases;

  double Kept() const;
  double Peak() const;  // base + kept + the largest phase
  const MemoryPhase* LargestPhase() const;
  // One line per phase and item, for -v and the tests.
  std::string Describe() const;
};

// The phases, each from the settings that size it.
MemoryPhase TargetRenderMemory(const MemoryModel& m, int target_spp);
MemoryPhase LmMemory(const MemoryModel& m, const LmOptions& o);
MemoryPhase LmRefineMemory(const MemoryModel& m, const LmOptions& o);
MemoryPhase AdamMemory(const MemoryModel& m, const AdamOptions& o);
// A render of every view (--eval-spp, --initial-spp, render --spp), with the
// ten derivative images if asked; `flag` names the paths' flag.
MemoryPhase RenderMemory(const MemoryModel& m, const std::string& name, const std::string& flag, int spp,
                         bool derivatives = false);
// `spp_flag`: the flag that set `deriv_spp`, named when the phase is refused.
MemoryPhase UncertaintyMemory(const MemoryModel& m, int deriv_spp, const std::string& spp_flag);
MemoryPhase ProbeMemory(const MemoryModel& m, const ProbeOptions& o);
// The Fisher information's two path sets, traced kFisherChunk pixels at a
// time; `flag` names the paths' flag (fisher's --spp, suite's --fisher-spp).
MemoryPhase FisherMemory(const MemoryModel& m, const FisherOptions& o, const std::string& flag);

// The targets (and the target render if one is rendered).
MemoryEstimate ExperimentMemory(const MemoryModel& m, const ExperimentOptions& o);
// One estimate's solver and final evaluation, added to `estimate`.
void AddEstimateMemory(const MemoryModel& m, const EstimateOptions& o, MemoryEstimate* estimate);

// The memory the process may use: the smallest of --memory-limit (if given),
// the cgroup's limit (v2 memory.max, v1 memory.limit_in_bytes, up the
// hierarchy) and physical memory; `source` says which.
struct MemoryLimit {
  double bytes = 0.0;
  std::string source;  // "--memory-limit", "the cgroup limit", "physical memory"
};
MemoryLimit AvailableMemory(uint64_t memory_limit_flag);

// Throws InputError when the estimate's peak exceeds the limit:
// "--lm-pixels 4194304 x 1280 paths (...) needs ~690 GiB, more than the 23.5 GiB available (physical memory)".
void CheckMemory(const MemoryEstimate& estimate, const MemoryLimit& limit);

// "690 GiB", "23.5 GiB", "231 MiB", "12 KiB".
std::string FormatBytes(double bytes);
// "500M", "1.5G", "2GiB", "1073741824": K, M, G, T are powers of 1024 (an
// optional "B" or "iB" after them); std::nullopt-like 0 for anything else.
uint64_t ParseMemorySize(const std::string& text);

// VmRSS and VmHWM of this process, in bytes (0 where /proc has none).
double ResidentBytes();
double PeakResidentBytes();

// The estimate command's check (before its targets): its phases against the limit.
void CheckEstimateMemory(const Experiment& e, const EstimateOptions& o);

}  // namespace hairceres
