#include "solve/memory_budget.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include <ceres/jet.h>
#include <glog/logging.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cost/jacobian_noise.h"
#include "solve/input_error.h"

namespace hairceres {
namespace {

// The constants below are bytes; docs/memory.md has the measurements that
// set them (docs/experiments/2026-12-17-memory.md).

// A record's own objects beside its paths: the shared_ptr's control block and
// the PathRecord, with malloc's headers.
constexpr double kRecordBytes = 128;
// A record being traced grows by doubling: while it is copied to twice its
// size (and when it is shrunk to fit) up to three times its paths are
// resident, two of them beyond the record kept.
constexpr double kTraceGrowth = 2.0;
// A render keeps one record per thread, cleared and refilled pixel after
// pixel: its capacity (up to twice the largest pixel's paths) plus the copy
// while it grows.
constexpr double kRenderRecordGrowth = 3.0;
// Per pixel of an LM subset beside its two records: the draw, the pixel, the
// residual block (PixelResidual and Ceres' block), and Ceres' dense QR
// problem (the Jacobian row and its copies, the residuals). A view whose
// exposure is fitted takes about 140 B more per pixel (ExposedPixelResidual
// is 104 B larger than a PixelResidual, and its Jacobian row has an eleventh
// column) and one double per exposure group: inside this constant's margin
// and under 0.1% of the default run's peak, so not counted apart.
constexpr double kLmPixelBytes = 1200;
// Per pixel of an Adam batch beside its records.
constexpr double kAdamPixelBytes = 200;
// Per pixel of the uncertainty beside its record: the residual block, the
// problem's CRS Jacobian and residuals, the covariance's dense Jacobian and
// SVD, and the pixel's PixelInformation (two 10 x 10 matrices). Fitted
// exposures add as little as in LM's subset (kLmPixelBytes).
constexpr double kUncertaintyPixelBytes = 1400 + sizeof(PixelInformation);
// Per probe pixel beside its two records: the pixel, its target and two values.
constexpr double kProbePixelBytes = 200;
// Per pixel of an image held or written: the float image itself is counted
// apart; this is its 8-bit PNG copy and the writer's buffers.
constexpr double kImageWriteBytes = 8;
// Per pixel of a target image being read: OpenImageIO's float RGBA buffer
// (16 B), the reader's own buffer of the file's values (PNG reads the whole
// image: up to 8 B for 16-bit RGBA) and the luminance image (4 B).
constexpr double kImageReadBytes = 16 + 8 + 4;
// Per outer iteration or step: its history row, iterate and note space.
constexpr double kHistoryBytes = 512;

// The uncertainty's pixels (solve/uncertainty.cpp).
size_t UncertaintyPixels(size_t covered) { return std::min<size_t>(2048, covered * 4); }

size_t TotalPixels(const MemoryModel& m) {
  size_t n = 0;
  for (size_t p : m.view_pixels) n += p;
  return n;
}

size_t LargestView(const MemoryModel& m) {
  size_t n = 0;
  for (size_t p : m.view_pixels) n = std::max(n, p);
  return n;
}

// Pixels in a solver's subset of `requested`: the covered ones at most
// (PixelSampler::DrawSubset).
double Drawn(const MemoryModel& m, int requested) { return double(std::min<size_t>(size_t(requested), m.covered)); }

// `records` records of `spp` paths each on average, and the tracing threads'
// growing records of at most `largest_spp` paths.
MemoryItem Records(const MemoryModel& m, const std::string& what, double records, double spp, double largest_spp) {
  const double kept = records * (spp * m.paths.bytes_per_path + kRecordBytes);
  const double growing = std::min(double(m.threads), records) * kTraceGrowth * largest_spp * m.paths.max_bytes_per_path;
  return {what, kept + growing};
}

std::string Paths(int pixels, int a, const std::string& flag_a, int b, const std::string& flag_b) {
  return std::to_string(pixels) + " x " + std::to_string(int64_t(a) + b) + " paths (" + flag_a + " " +
         std::to_string(a) + " + " + flag_b + " " + std::to_string(b) + ")";
}

// A solver's subset or batch: each pixel's value and variation records.
MemoryItem SolverRecords(const MemoryModel& m, const std::string& pixels_flag, double pixels, int spp,
                         const std::string& spp_flag, int deriv_spp, const std::string& deriv_flag) {
  return Records(m, pixels_flag + " " + Paths(int(pixels), spp, spp_flag, deriv_spp, deriv_flag), 2.0 * pixels,
                 0.5 * (double(spp) + deriv_spp), std::max(spp, deriv_spp));
}

std::optional<double> ReadNumber(const std::string& path) {
  std::ifstream in(path);
  std::string text;
  if (!(in >> text) || text == "max") return std::nullopt;
  try {
    return std::stod(text);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// The smallest limit of this process's memory cgroup and its parents.
std::optional<double> CgroupLimit() {
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  std::optional<double> limit;
  const auto take = [&](const std::optional<double>& v) {
    // v1 reports "no limit" as a number near 2^63.
    if (v && *v > 0 && *v < 1e18) limit = limit ? std::min(*limit, *v) : *v;
  };
  while (std::getline(in, line)) {
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1);
    std::string path = line.substr(b + 1);
    const bool v2 = line.compare(0, a, "0") == 0 && controllers.empty();
    const bool v1 = controllers == "memory" || controllers.find("memory,") == 0 ||
                    controllers.find(",memory") != std::string::npos;
    if (!v1 && !v2) continue;
    const std::string root = v2 ? "/sys/fs/cgroup" : "/sys/fs/cgroup/memory";
    const std::string file = v2 ? "/memory.max" : "/memory.limit_in_bytes";
    // Up the hierarchy: a parent's limit binds too.
    while (true) {
      take(ReadNumber(root + path + file));
      if (path.empty() || path == "/") break;
      path = path.substr(0, path.rfind('/'));
    }
  }
  return limit;
}

double StatusBytes(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string prefix = std::string(key) + ":";
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) == 0) return 1024.0 * std::atof(line.c_str() + prefix.size());
  }
  return 0.0;
}

}  // namespace

PathFootprint MeasurePathFootprint(const std::vector<const PathTracer*>& tracers, const std::vector<PixelRef>& pixels,
                                   const std::vector<FurParams<double>>& at, int threads, int max_pixels,
                                   int paths_per_pixel) {
  PathFootprint f;
  f.paths_per_pixel = paths_per_pixel;
  if (pixels.empty()) return f;
  std::vector<PixelRef> pilot;
  const size_t n = std::min<size_t>(pixels.size(), size_t(std::max(1, max_pixels)));
  for (size_t k = 0; k < n; ++k) pilot.push_back(pixels[k * pixels.size() / n]);
  std::vector<double> bytes(pilot.size() * at.size());
  tbb::task_arena arena(std::max(1, threads));
  arena.execute([&] {
    tbb::parallel_for(size_t(0), bytes.size(), [&](size_t j) {
      const PixelRef& px = pilot[j % pilot.size()];
      PathRecord record;
      RenderCounters counters;
      tracers[px.view]->TracePixel(px.x, px.y, at[j / pilot.size()], paths_per_pixel, HashSeed(0x3e3e, {j}), &record,
                                   &counters);
      bytes[j] = double(record.ops.size() * sizeof(PathOp)) / paths_per_pixel;
    });
  });
  double sum = 0.0;
  for (double b : bytes) {
    sum += b;
    f.max_bytes_per_path = std::max(f.max_bytes_per_path, b);
  }
  f.bytes_per_path = sum / double(bytes.size());
  f.pixels = int(bytes.size());
  VLOG(1) << "memory: a path takes " << f.bytes_per_path << " B in its record on average, "
          << f.max_bytes_per_path << " B at the pilot's largest pixel (" << f.pixels << " pixels x "
          << paths_per_pixel << " paths)";
  return f;
}

MemoryModel ModelOf(const Experiment& e, const ExperimentOptions& o) {
  MemoryModel m;
  m.resident = ResidentBytes();
  // TBB gives an arena at most as many threads as there are cores.
  m.threads = std::max(1, std::min<int>(e.setup.threads, int(std::max(1u, std::thread::hardware_concurrency()))));
  m.covered = e.pool.size();
  for (const View& view : e.setup.scene.views) {
    m.view_pixels.push_back(size_t(view.camera.width) * size_t(view.camera.height));
    if (o.target_path.empty() && view.target_path.empty()) m.renders_target = true;
  }
  std::vector<const PathTracer*> tracers;
  for (const auto& t : e.tracers) tracers.push_back(t.get());
  std::vector<FurParams<double>> at = {e.init};
  if (e.truth) at.push_back(*e.truth);
  m.paths = MeasurePathFootprint(tracers, e.pool, at, e.setup.threads);
  return m;
}

double MemoryPhase::Bytes() const {
  double sum = 0.0;
  for (const MemoryItem& item : items) sum += item.bytes;
  return sum;
}

const MemoryItem& MemoryPhase::Largest() const {
  CHECK(!items.empty());
  return *std::max_element(items.begin(), items.end(),
                           [](const MemoryItem& a, const MemoryItem& b) { return a.bytes < b.bytes; });
}

double MemoryEstimate::Kept() const {
  double sum = 0.0;
  for (const MemoryItem& item : kept) sum += item.bytes;
  return sum;
}

const MemoryPhase* MemoryEstimate::LargestPhase() const {
  const MemoryPhase* largest = nullptr;
  for (const MemoryPhase& p : phases) {
    if (!largest || p.Bytes() > largest->Bytes()) largest = &p;
  }
  return largest;
}

double MemoryEstimate::Peak() const {
  const MemoryPhase* largest = LargestPhase();
  return base + Kept() + (largest ? largest->Bytes() : 0.0);
}

std::string MemoryEstimate::Describe() const {
  std::ostringstream s;
  s << "memory: peak ~" << FormatBytes(Peak()) << " = " << FormatBytes(base) << " resident at the estimate + "
    << FormatBytes(Kept()) << " kept + the largest phase\n";
  for (const MemoryItem& item : kept) s << "memory:   kept: " << item.what << ": " << FormatBytes(item.bytes) << "\n";
  for (const MemoryPhase& p : phases) {
    s << "memory:   " << p.name << ": " << FormatBytes(p.Bytes()) << "\n";
    for (const MemoryItem& item : p.items) s << "memory:     " << item.what << ": " << FormatBytes(item.bytes) << "\n";
  }
  return s.str();
}

MemoryPhase TargetRenderMemory(const MemoryModel& m, int target_spp) {
  MemoryPhase p{"target render", {}};
  p.items.push_back({"--target-spp " + std::to_string(target_spp) + " paths of one pixel per thread (" +
                         std::to_string(m.threads) + " threads)",
                     m.threads * kRenderRecordGrowth * target_spp * m.paths.max_bytes_per_path});
  p.items.push_back({"the target image and its cache file", LargestView(m) * (4.0 + kImageWriteBytes)});
  return p;
}

namespace {

// One LM subset's paths, residual blocks and the sampler.
MemoryPhase LmSubsetMemory(const MemoryModel& m, const std::string& name, const std::string& pixels_flag,
                           int requested, int spp, const std::string& spp_flag, int deriv_spp,
                           const std::string& deriv_flag) {
  const double pixels = Drawn(m, requested);
  MemoryPhase p{name, {}};
  p.items.push_back(SolverRecords(m, pixels_flag, pixels, spp, spp_flag, deriv_spp, deriv_flag));
  p.items.push_back({pixels_flag + " " + std::to_string(int(pixels)) + " residual blocks and Ceres' dense problem",
                     pixels * kLmPixelBytes});
  p.items.push_back({"the pixel sampler", double(m.covered) * (sizeof(PixelRef) + sizeof(int))});
  return p;
}

}  // namespace

MemoryPhase LmMemory(const MemoryModel& m, const LmOptions& o) {
  MemoryPhase p = LmSubsetMemory(m, "LM outer iteration", "--lm-pixels", o.pixels, o.spp, "--lm-spp", o.deriv_spp,
                                 "--lm-deriv-spp");
  p.items.push_back({"--lm-outer " + std::to_string(o.max_outer) + " iterations' history", o.max_outer * kHistoryBytes});
  return p;
}

MemoryPhase LmRefineMemory(const MemoryModel& m, const LmOptions& o) {
  return LmSubsetMemory(m, "LM refinement", "--lm-refine-pixels", o.refine_pixels, o.refine_spp, "--lm-refine-spp",
                        o.refine_deriv_spp, "--lm-refine-deriv-spp");
}

MemoryPhase AdamMemory(const MemoryModel& m, const AdamOptions& o) {
  const double pixels = Drawn(m, o.batch);
  MemoryPhase p{"Adam step", {}};
  p.items.push_back(
      SolverRecords(m, "--adam-batch", pixels, o.spp, "--adam-spp", o.deriv_spp, "--adam-deriv-spp"));
  p.items.push_back({"the pixel sampler and the batch", m.covered * sizeof(PixelRef) + pixels * kAdamPixelBytes});
  // Steps until the time budget: at most one every millisecond or so; count a
  // long run's history (600 s at 10 steps a second).
  p.items.push_back({"the steps' history", (o.steps > 0 ? o.steps : 6000) * kHistoryBytes});
  return p;
}

MemoryPhase RenderMemory(const MemoryModel& m, const std::string& name, const std::string& flag, int spp,
                         bool derivatives) {
  MemoryPhase p{name, {}};
  p.items.push_back({flag + " " + std::to_string(spp) + " paths of one pixel per thread (" +
                         std::to_string(m.threads) + " threads)",
                     m.threads * kRenderRecordGrowth * spp * m.paths.max_bytes_per_path});
  const double pixels = double(TotalPixels(m));
  if (derivatives) {
    // render writes one view at a time: its radiance and ten derivative
    // channels, and the writer's copy of the largest.
    p.items.push_back({"--derivatives: ten float channels per pixel of the largest view",
                       double(LargestView(m)) * (4.0 + 40.0 + 40.0)});
  } else {
    // Every view's image, its error map (doubles) and their PNG copies.
    p.items.push_back({"the images of every view", pixels * (4.0 + 8.0 + kImageWriteBytes)});
  }
  return p;
}

MemoryPhase UncertaintyMemory(const MemoryModel& m, int deriv_spp, const std::string& spp_flag) {
  const double pixels = double(UncertaintyPixels(m.covered));
  MemoryPhase p{"uncertainty", {}};
  p.items.push_back(Records(m, std::to_string(int(pixels)) + " pixels x " + spp_flag + " " + std::to_string(deriv_spp) +
                                   " paths (the uncertainty)",
                            pixels, deriv_spp, deriv_spp));
  p.items.push_back({"its residual blocks, covariance and information", pixels * kUncertaintyPixelBytes});
  // Each thread's paths replayed one by one in Jets.
  p.items.push_back({spp_flag + " " + std::to_string(deriv_spp) + " per-path derivatives per thread",
                     double(m.threads) * deriv_spp * sizeof(ceres::Jet<double, kNumFurParams>)});
  p.items.push_back({"the pixel sampler", double(m.covered) * sizeof(PixelRef)});
  return p;
}

MemoryPhase ProbeMemory(const MemoryModel& m, const ProbeOptions& o) {
  MemoryPhase p{"probe", {}};
  p.items.push_back(Records(m,
                            "--probe-pixels " + std::to_string(o.pixels) + " x 2 x --probe-spp " +
                                std::to_string(o.spp) + " paths",
                            2.0 * o.pixels, o.spp, o.spp));
  p.items.push_back({"the probe's pixels", double(o.pixels) * kProbePixelBytes + m.covered * sizeof(PixelRef)});
  return p;
}

MemoryPhase FisherMemory(const MemoryModel& m, const FisherOptions& o, const std::string& flag) {
  const double pixels = o.pixels > 0 ? double(o.pixels) : double(m.covered);
  const double chunk = std::min(pixels, double(kFisherChunk));
  const std::string paths = flag + " " + std::to_string(o.spp);
  MemoryPhase p{"Fisher information", {}};
  p.items.push_back(Records(m, std::to_string(int(chunk)) + " pixels a chunk x 2 x " + paths + " paths", 2.0 * chunk,
                            o.spp, o.spp));
  // Each thread's two sets replayed in Jets.
  p.items.push_back({paths + " x 2 per-path derivatives per thread",
                     double(m.threads) * 2.0 * o.spp * sizeof(ceres::Jet<double, kNumFurParams>)});
  p.items.push_back({std::to_string(int(pixels)) + " pixels' values and Jacobians",
                     pixels * double(sizeof(FisherPixel) + sizeof(PixelRef)) + m.covered * sizeof(PixelRef)});
  return p;
}

MemoryEstimate ExperimentMemory(const MemoryModel& m, const ExperimentOptions& o) {
  MemoryEstimate est;
  est.base = m.resident;
  est.kept.push_back({"the targets", double(TotalPixels(m)) * 4.0});
  if (m.renders_target) {
    est.phases.push_back(TargetRenderMemory(m, o.target_spp));
  } else {
    est.phases.push_back({"target load", {{"a target image being read", double(LargestView(m)) * kImageReadBytes}}});
  }
  return est;
}

void AddEstimateMemory(const MemoryModel& m, const EstimateOptions& o, MemoryEstimate* est) {
  if (o.solver == Solver::kAdam) {
    est->phases.push_back(AdamMemory(m, o.adam));
  } else {
    est->phases.push_back(LmMemory(m, o.lm));
    // The global phase's judge (--lm-starts).
    if (o.lm.starts > 1) est->phases.push_back(ProbeMemory(m, {o.lm.explore_probe_pixels, o.lm.explore_probe_spp}));
    if (o.lm.refine_pixels > 0) est->phases.push_back(LmRefineMemory(m, o.lm));
  }
  const EvaluationOptions& ev = o.evaluation;
  if (ev.render_initial) {
    est->phases.push_back(RenderMemory(m, "initial render", "--initial-spp", std::min(ev.eval_spp, ev.initial_spp)));
  }
  est->phases.push_back(RenderMemory(m, "estimate render", "--eval-spp", ev.eval_spp));
  if (ev.uncertainty) {
    est->phases.push_back(
        UncertaintyMemory(m, o.UncertaintySpp(), ev.uncertainty_spp > 0 ? "--uncertainty-spp" : "--lm-deriv-spp"));
  }
}

MemoryLimit AvailableMemory(uint64_t flag) {
  MemoryLimit limit;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  limit.bytes = pages > 0 && page > 0 ? double(pages) * double(page) : std::numeric_limits<double>::infinity();
  limit.source = "physical memory";
  if (const std::optional<double> cgroup = CgroupLimit(); cgroup && *cgroup < limit.bytes) {
    limit.bytes = *cgroup;
    limit.source = "the cgroup limit";
  }
  if (flag > 0 && double(flag) < limit.bytes) {
    limit.bytes = double(flag);
    limit.source = "--memory-limit";
  }
  return limit;
}

void CheckMemory(const MemoryEstimate& est, const MemoryLimit& limit) {
  const double peak = est.Peak();
  const MemoryPhase* largest = est.LargestPhase();
  // -v only: bad input prints one line and nothing else.
  VLOG(1) << "\n"
          << est.Describe() << "memory: estimated peak ~" << FormatBytes(peak)
          << (largest ? " (" + largest->name + ")" : std::string()) << ", " << FormatBytes(limit.bytes)
          << " available (" << limit.source << ")";
  if (peak <= limit.bytes) return;
  const std::string available = ", more than the " + FormatBytes(limit.bytes) + " available (" + limit.source + ")";
  const MemoryPhase* phase = est.LargestPhase();
  if (!phase || est.base + est.Kept() > limit.bytes) {
    throw InputError("the scene and its targets alone need ~" + FormatBytes(est.base + est.Kept()) + available);
  }
  throw InputError(phase->Largest().what + " needs ~" + FormatBytes(peak) + " (" + phase->name + ")" + available);
}

std::string FormatBytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 6) {
    bytes /= 1024.0;
    ++u;
  }
  char text[32];
  std::snprintf(text, sizeof(text), bytes >= 100 || u == 0 ? "%.0f %s" : "%.3g %s", bytes, units[u]);
  return text;
}

uint64_t ParseMemorySize(const std::string& text) {
  size_t end = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &end);
  } catch (const std::exception&) {
    return 0;
  }
  std::string unit = text.substr(end);
  double scale = 1.0;
  if (!unit.empty()) {
    const std::string prefixes = "KMGT";
    const size_t k = prefixes.find(char(std::toupper(unsigned(unit[0]))));
    if (k == std::string::npos) return 0;
    scale = std::pow(1024.0, double(k + 1));
    unit = unit.substr(1);
    if (unit != "" && unit != "B" && unit != "iB" && unit != "b") return 0;
  }
  const double bytes = value * scale;
  if (!std::isfinite(bytes) || bytes < 1.0 || bytes > 1.8e19) return 0;
  return uint64_t(bytes);
}

double ResidentBytes() { return StatusBytes("VmRSS"); }
double PeakResidentBytes() { return StatusBytes("VmHWM"); }

void CheckEstimateMemory(const Experiment& e, const EstimateOptions& o) {
  const MemoryModel m = ModelOf(e, o.experiment);
  MemoryEstimate est = ExperimentMemory(m, o.experiment);
  AddEstimateMemory(m, o, &est);
  CheckMemory(est, AvailableMemory(o.experiment.memory_limit));
}

}  // namespace hairceres
