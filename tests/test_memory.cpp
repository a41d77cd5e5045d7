// The memory estimate (solve/memory_budget.h): sizes and limits, the refusal
// of settings that cannot fit before any work (exit 2, one line naming the
// flags), the cap of requests beyond the scene, and the estimate against the
// measured peak of the CLI on the tiny scene (tests/scenes/tiny.json).
#include <sys/resource.h>
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cost/pixel_sampling.h"
#include "solve/input_error.h"
#include "solve/memory_budget.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kMiB = 1024.0 * 1024.0;
constexpr double kGiB = 1024.0 * kMiB;

TEST(MemorySize, ParsesPowersOf1024) {
  EXPECT_EQ(ParseMemorySize("1048576"), 1048576u);
  EXPECT_EQ(ParseMemorySize("500M"), 500u * 1024 * 1024);
  EXPECT_EQ(ParseMemorySize("500MB"), 500u * 1024 * 1024);
  EXPECT_EQ(ParseMemorySize("2GiB"), 2ull * 1024 * 1024 * 1024);
  EXPECT_EQ(ParseMemorySize("1.5g"), uint64_t(1.5 * kGiB));
  EXPECT_EQ(ParseMemorySize("64k"), 64u * 1024);
  EXPECT_EQ(ParseMemorySize("1T"), 1ull << 40);
  for (const char* bad : {"", "M", "0", "-1G", "12X", "1GG", "nan", "inf", "1e30"}) {
    EXPECT_EQ(ParseMemorySize(bad), 0u) << bad;
  }
}

TEST(MemorySize, FormatsWithBinaryUnits) {
  EXPECT_EQ(FormatBytes(512), "512 B");
  EXPECT_EQ(FormatBytes(12 * 1024), "12 KiB");
  EXPECT_EQ(FormatBytes(231 * kMiB), "231 MiB");
  EXPECT_EQ(FormatBytes(23.5 * kGiB), "23.5 GiB");
  EXPECT_EQ(FormatBytes(690 * kGiB), "690 GiB");
}

TEST(MemoryLimit, TheFlagLowersItNeverRaisesIt) {
  const MemoryLimit machine = AvailableMemory(0);
  EXPECT_GT(machine.bytes, 64 * kMiB);
  EXPECT_TRUE(machine.source == "physical memory" || machine.source == "the cgroup limit") << machine.source;
  const MemoryLimit small = AvailableMemory(100 << 20);
  EXPECT_EQ(small.bytes, 100 * kMiB);
  EXPECT_EQ(small.source, "--memory-limit");
  const MemoryLimit huge = AvailableMemory(uint64_t(1) << 60);
  EXPECT_EQ(huge.bytes, machine.bytes);
  EXPECT_EQ(huge.source, machine.source);
}

TEST(MemoryEstimate, PeakIsTheBaseTheKeptAndTheLargestPhase) {
  MemoryEstimate e;
  e.base = 100 * kMiB;
  e.kept = {{"targets", 10 * kMiB}};
  e.phases = {{"LM outer iteration", {{"--lm-pixels 128 x 1280 paths", 50 * kMiB}, {"problem", 5 * kMiB}}},
              {"uncertainty", {{"2048 pixels x --lm-deriv-spp 256 paths", 70 * kMiB}}}};
  EXPECT_DOUBLE_EQ(e.Peak(), 180 * kMiB);
  EXPECT_EQ(e.LargestPhase()->name, "uncertainty");
  EXPECT_NO_THROW(CheckMemory(e, {180 * kMiB, "--memory-limit"}));
  const std::string refused = testing::ErrorMessageOf<InputError>([&] { CheckMemory(e, {150 * kMiB, "physical memory"}); });
  EXPECT_EQ(refused,
            "2048 pixels x --lm-deriv-spp 256 paths needs ~180 MiB (uncertainty), more than the 150 MiB available "
            "(physical memory)");
  const std::string base = testing::ErrorMessageOf<InputError>([&] { CheckMemory(e, {105 * kMiB, "--memory-limit"}); });
  EXPECT_NE(base.find("the scene and its targets alone need ~110 MiB"), std::string::npos) << base;
}

// 1000 covered pixels of one 64 x 64 view, 100 bytes per path (150 at most).
MemoryModel SmallModel() {
  MemoryModel m;
  m.threads = 2;
  m.covered = 1000;
  m.view_pixels = {64 * 64};
  m.paths.bytes_per_path = 100;
  m.paths.max_bytes_per_path = 150;
  return m;
}

TEST(MemoryEstimate, RecordsScaleWithPixelsAndPaths) {
  const MemoryModel m = SmallModel();
  LmOptions lm;
  lm.pixels = 100;
  lm.spp = 1000;
  lm.deriv_spp = 200;
  const double small = LmMemory(m, lm).Bytes();
  lm.pixels = 200;
  const double twice = LmMemory(m, lm).Bytes();
  // Twice the pixels: twice the records (100 x 1200 paths of 100 bytes each more).
  EXPECT_NEAR(twice - small, 100 * 1200 * 100.0, 0.05 * 100 * 1200 * 100.0);
  // Beyond the covered pixels nothing grows: each is used once.
  lm.pixels = 1000;
  const double all = LmMemory(m, lm).Bytes();
  lm.pixels = 4194304;
  EXPECT_DOUBLE_EQ(LmMemory(m, lm).Bytes(), all);
  EXPECT_NE(LmMemory(m, lm).Largest().what.find("--lm-pixels 1000 x 1200 paths (--lm-spp 1000 + --lm-deriv-spp 200)"),
            std::string::npos);
}

// The refinement is a phase of its own, sized by its own pixels and paths,
// and part of the estimate's memory only when asked for.
TEST(MemoryEstimate, TheRefinementCountsItsOwnPixelsAndPaths) {
  const MemoryModel m = SmallModel();
  LmOptions lm;
  lm.pixels = 1000;
  lm.spp = 1000;
  lm.deriv_spp = 200;
  lm.refine_pixels = 4194304;
  lm.refine_spp = 1000;
  lm.refine_deriv_spp = 200;
  const MemoryPhase refine = LmRefineMemory(m, lm);
  EXPECT_NE(refine.Largest().what.find("--lm-refine-pixels 1000 x 1200 paths (--lm-refine-spp 1000 + "
                                       "--lm-refine-deriv-spp 200)"),
            std::string::npos)
      << refine.Largest().what;
  // The same records as an outer iteration of as many pixels and paths.
  EXPECT_DOUBLE_EQ(refine.Largest().bytes, LmMemory(m, lm).Largest().bytes);
  lm.refine_spp = 4000;
  EXPECT_GT(LmRefineMemory(m, lm).Bytes(), 3.0 * refine.Bytes());

  EstimateOptions o;
  o.lm = lm;
  MemoryEstimate with, without;
  AddEstimateMemory(m, o, &with);
  o.lm.refine_pixels = 0;
  AddEstimateMemory(m, o, &without);
  ASSERT_EQ(with.phases.size(), without.phases.size() + 1);
  EXPECT_GT(with.Peak(), without.Peak());
}

TEST(PixelSamplerSubset, MoreThanThePoolUsesEachPixelOnce) {
  std::vector<PixelRef> pool;
  for (int i = 0; i < 10; ++i) pool.push_back({0, i, 0, 0.1 * i, 0.1 * i});
  for (PixelSampling strategy : {PixelSampling::kUniform, PixelSampling::kBalanced}) {
    const PixelSampler sampler(pool, strategy);
    Rng rng(1), same(1);
    const std::vector<SampledPixel> every = sampler.DrawSubset(11, rng);
    ASSERT_EQ(every.size(), 10u);
    for (int i = 0; i < 10; ++i) {
      EXPECT_EQ(every[i].index, i);
      EXPECT_EQ(every[i].weight, 1.0);
    }
    // Up to the pool's size it is Draw, with its duplicates.
    const std::vector<SampledPixel> drawn = sampler.DrawSubset(10, rng);
    const std::vector<SampledPixel> reference = sampler.Draw(10, same);
    ASSERT_EQ(drawn.size(), reference.size());
    for (size_t k = 0; k < drawn.size(); ++k) EXPECT_EQ(drawn[k].index, reference[k].index);
  }
}

using testing::kTinyScene;

// The CLI on the tiny scene, its peak resident memory measured by wait4.
class MemoryCli : public testing::TinySceneCliTest {
 protected:
  struct Measured {
    testing::CommandResult result;
    double peak_bytes = 0.0;  // ru_maxrss of the process
  };

  // `args` split at spaces (no shell), run to the end.
  Measured RunMeasured(const std::string& args) {
    std::vector<std::string> words;
    std::istringstream in(args);
    for (std::string w; in >> w;) words.push_back(w);
    Measured m;
    const pid_t pid = Start(words);
    if (pid <= 0) return m;
    int raw = 0;
    struct rusage usage {};
    if (::wait4(pid, &raw, 0, &usage) == pid && WIFEXITED(raw)) m.result.status = WEXITSTATUS(raw);
    m.result.out = testing::ReadText(dir_ / "stdout");
    m.result.err = testing::ReadText(dir_ / "stderr");
    m.peak_bytes = 1024.0 * double(usage.ru_maxrss);
    return m;
  }

  // The tiny scene's estimate with a target of 512 paths (the estimator
  // tests' cached one), into out/<name>.
  std::string EstimateArgs(const std::string& name, const std::string& extra) {
    const bool target_spp = extra.find("--target-spp") != std::string::npos;
    return "--scene " + kTinyScene + " --truth " + truth_ + (target_spp ? "" : " --target-spp 512") +
           " --threads 2 --out " + (dir_ / "out" / name).string() + " " + extra;
  }

  // Refused: exit 2, one line naming `words`, no output folder.
  void ExpectRefused(const std::string& args, const std::vector<std::string>& words, const fs::path& out = {}) {
    const testing::CommandResult r = Run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("hairceres: ", 0), 0u) << r.err;
    for (const std::string& w : words) EXPECT_NE(r.err.find(w), std::string::npos) << w << " in " << r.err;
    if (!out.empty()) {
      EXPECT_FALSE(fs::exists(out)) << out;
    }
  }
};

// The estimate that -v prints: "memory: estimated peak ~232 MiB (...)".
double EstimatedPeak(const std::string& err) {
  std::smatch m;
  const std::regex line("memory: estimated peak ~([0-9.]+) (B|KiB|MiB|GiB)");
  if (!std::regex_search(err, m, line)) return NAN;
  const std::string unit = m[2];
  const double scale = unit == "GiB" ? kGiB : unit == "MiB" ? kMiB : unit == "KiB" ? 1024.0 : 1.0;
  return std::stod(m[1]) * scale;
}

// Every command refuses, before any work, what cannot fit: the estimate, both
// solvers, compare, sweep, probe, render, fisher and suite, each naming its flags.
TEST_F(MemoryCli, SettingsThatCannotFitAreRefusedBeforeAnyWork) {
  const std::string limit = " --memory-limit 1G";
  const fs::path out = dir_ / "out" / "refused";
  ExpectRefused(EstimateArgs("refused", "--lm-pixels 4194304 --lm-spp 1048576") + limit,
                {"--lm-pixels 545 x 1048832 paths (--lm-spp 1048576 + --lm-deriv-spp 256) needs ~", "GiB (LM outer iteration)",
                 "more than the 1 GiB available (--memory-limit)"},
                out);
  ExpectRefused(EstimateArgs("refused", "--solver adam --adam-batch 500 --adam-spp 16777216") + limit,
                {"--adam-batch 500 x 16777344 paths (--adam-spp 16777216 + --adam-deriv-spp 128)", "(Adam step)"}, out);
  ExpectRefused(EstimateArgs("refused", "--target-spp 16777216") + limit,
                {"--target-spp 16777216 paths of one pixel per thread", "(target render)"}, out);
  ExpectRefused(EstimateArgs("refused", "--eval-spp 16777216") + limit, {"--eval-spp 16777216", "(estimate render)"},
                out);
  ExpectRefused(EstimateArgs("refused", "--lm-deriv-spp 1048576") + limit,
                {"2048 pixels x --lm-deriv-spp 1048576 paths (the uncertainty)"}, out);
  // Its own path count, when given, is the one named.
  ExpectRefused(EstimateArgs("refused", "--uncertainty-spp 1048576") + limit,
                {"2048 pixels x --uncertainty-spp 1048576 paths (the uncertainty)"}, out);
  // Without the flag the machine's own limit applies.
  ExpectRefused(EstimateArgs("refused", "--lm-pixels 4194304 --lm-spp 1048576"),
                {"--lm-pixels 545 x 1048832 paths", " available ("}, out);
  ExpectRefused("compare " + EstimateArgs("refused", "--probe-pixels 1048576 --probe-spp 1048576") + limit,
                {"--probe-pixels 1048576 x 2 x --probe-spp 1048576 paths", "(probe)"}, out);
  ExpectRefused("sweep " + EstimateArgs("refused", "--lm-spp 64,1048576 --solvers lm") + limit,
                {"--lm-spp 1048576"}, out);
  ExpectRefused("probe --scene " + kTinyScene + " --truth " + truth_ + " --params " + truth_ +
                    " --probe-spp 1048576 -o " + (dir_ / "probe.json").string() + limit,
                {"--probe-pixels 2048 x 2 x --probe-spp 1048576 paths"}, dir_ / "probe.json");
  ExpectRefused("render --scene " + kTinyScene + " --params " + truth_ + " --spp 1048576 -o " +
                    (dir_ / "r.exr").string() + " --memory-limit 200M",
                {"--spp 1048576 paths of one pixel per thread", "more than the 200 MiB available (--memory-limit)"},
                dir_ / "r.exr");
  ExpectRefused("fisher --scene " + kTinyScene + " --params " + truth_ + " --spp 1048576 -o " +
                    (dir_ / "fisher.json").string() + limit,
                {"256 pixels a chunk x 2 x --spp 1048576 paths", "(Fisher information)"}, dir_ / "fisher.json");
  ExpectRefused("suite --quick --truths 0 --fisher-spp 1048576 --out " + (dir_ / "suite").string() + limit,
                {"--fisher-spp 1048576 paths", "(Fisher information)"}, dir_ / "suite" / "suite.json");
  // A limit below what the scene itself takes: nothing can run.
  ExpectRefused(EstimateArgs("refused", "--memory-limit 20M"),
                {"the scene and its targets alone need ~", "more than the 20 MiB available (--memory-limit)"}, out);
  // A size the flag cannot read is a usage error.
  const testing::CommandResult bad = Run(EstimateArgs("refused", "--memory-limit 12X"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--memory-limit"), std::string::npos) << bad.err;
}

// The command: 4194304 LM pixels on a scene that covers 545 use each
// covered pixel once, say so, and stay small.
TEST_F(MemoryCli, LmPixelsBeyondTheSceneUseEachCoveredPixelOnce) {
  const Measured m = RunMeasured(EstimateArgs("capped",
                                              "--lm-pixels 4194304 --lm-outer 1 --lm-spp 64 --lm-deriv-spp 64 "
                                              "--lm-inner 1 --eval-spp 16 --initial-spp 16"));
  ASSERT_EQ(m.result.status, 0) << m.result.err;
  const std::string note = "--lm-pixels 4194304 is more than the 545 covered pixels: each outer iteration uses each "
                           "covered pixel once";
  EXPECT_NE(m.result.err.find(note), std::string::npos) << m.result.err;
  const json r = json::parse(testing::ReadText(dir_ / "out" / "capped" / "result.json"));
  EXPECT_EQ(r["notes"][0], note);
  EXPECT_EQ(r["iterations"], 1);
  EXPECT_LT(m.peak_bytes, 400 * kMiB);
}

// The estimate against the measured peak, within a factor 1.5: small
// settings (the scene's own memory dominates), an LM subset and an Adam batch
// whose path records are the larger part, and a render with derivatives.
TEST_F(MemoryCli, EstimateIsWithinAFactorOneAndAHalfOfTheMeasuredPeak) {
  struct Case {
    std::string name, args;
  };
  const std::string quick = " --eval-spp 16 --initial-spp 16 -v";
  const std::vector<Case> cases = {
      {"lm_small", EstimateArgs("lm_small", "--lm-outer 1 --lm-pixels 64 --lm-spp 64 --lm-deriv-spp 64 --lm-inner 1") + quick},
      {"lm_records", EstimateArgs("lm_records", "--lm-outer 1 --lm-pixels 545 --lm-spp 2048 --lm-deriv-spp 64 "
                                                "--lm-inner 1 --lm-line-search off") + quick},
      // (its uncertainty with 32 paths a pixel: 7 s less, and the Adam step the largest phase)
      {"adam_records", EstimateArgs("adam_records", "--solver adam --adam-steps 1 --adam-batch 128 --adam-spp 8192 "
                                                    "--adam-deriv-spp 32 --lm-deriv-spp 32") + quick},
      {"render", "-v render --scene " + kTinyScene + " --params " + truth_ + " --spp 64 --derivatives " +
                     (dir_ / "d.exr").string() + " -o " + (dir_ / "r.exr").string()},
  };
  for (const Case& c : cases) {
    const Measured m = RunMeasured(c.args);
    ASSERT_EQ(m.result.status, 0) << c.name << "\n" << m.result.err;
    const double estimate = EstimatedPeak(m.result.err);
    ASSERT_TRUE(std::isfinite(estimate)) << c.name << "\n" << m.result.err;
    std::printf("%s: estimated %.1f MiB, measured %.1f MiB\n", c.name.c_str(), estimate / kMiB, m.peak_bytes / kMiB);
    EXPECT_LT(estimate, 1.5 * m.peak_bytes) << c.name;
    EXPECT_GT(estimate, m.peak_bytes / 1.5) << c.name;
  }
}

}  // namespace
}  // namespace hairceres
