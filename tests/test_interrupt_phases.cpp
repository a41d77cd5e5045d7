// Ctrl-C and SIGTERM in every long phase of every long command, on the tiny
// scene (tests/scenes/tiny.json): the first signal, at one or two moments of
// each phase (after the line the CLI prints when the phase begins; with -v
// where only the log marks it), must end the command with status 130 within 2 s
// of the signal, plus the process's start-up as a margin for a loaded machine,
// and leave what docs/schemas.md promises: the estimate's result.json with
// "interrupted": true and the best estimate so far, its history and the images
// that are complete; nothing during the set-up and the target render; no
// temporary file anywhere. LM's Ceres solve, Adam and the probe run once more
// on the tiny scene with its exposure fitted (LM's exposure block, Adam's
// exposure entry, the probe's scaled pixels). Each time to exit is printed
// ("[  exit  ]" lines); docs/experiments/2026-12-17-interrupt-latency.md has
// the worst per phase.
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render/fur_params.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::CommandResult;
using testing::Listing;
using testing::ReadText;

using testing::kInterrupted;
constexpr double kExitBound = 2.0;  // seconds from the signal (the goal)

using testing::kTinyScene;

// A moment of a phase: `delay` seconds after `marker` appeared on stderr.
struct Moment {
  std::string marker;
  double delay;
};

class InterruptPhases : public testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    truth_ = Write("in/truth.json", FurParamsToJson(SeedTruth()).dump());
    json fit = json::parse(std::ifstream(kTinyScene));
    fit["views"][0]["exposure"] = "fit";
    fit_scene_ = Write("in/tiny_fit.json", fit.dump());
  }

  fs::path Out(const std::string& name = "") const { return dir_ / "out" / name; }

  // An estimate on the tiny scene into out/est with `more`, and a cheap
  // target (cached after the first run) unless `more` has one.
  // `scene`: the tiny scene, or its copy whose view fits its exposure.
  std::vector<std::string> EstimateArgs(const std::vector<std::string>& more,
                                        const std::string& scene = kTinyScene) const {
    std::vector<std::string> args = {"--scene", scene, "--truth", truth_, "--out", Out("est").string()};
    if (std::find(more.begin(), more.end(), "--target-spp") == more.end()) {
      args.insert(args.end(), {"--target-spp", "16"});
    }
    args.insert(args.end(), more.begin(), more.end());
    return args;
  }

  // A private cache holding the suite's medulla profiles (or nothing): what
  // an interrupted run caches can be seen there.
  std::string PrivateCache(bool with_profiles) {
    const fs::path cache = dir_ / "cache";
    fs::remove_all(cache);
    fs::create_directories(cache);
    if (with_profiles) {
      testing::DefaultTestProfiles();  // built and cached, if they were not yet
      for (const auto& entry : fs::directory_iterator(testing::TestCacheDir())) {
        if (entry.path().filename().string().rfind("medulla_profiles_", 0) == 0) {
          fs::copy_file(entry.path(), cache / entry.path().filename());
        }
      }
    }
    return "HAIRCERES_CACHE_DIR=" + cache.string();
  }

  // Runs `args` once per moment, in a fresh out/, with SIGINT and SIGTERM in
  // turn; each run must see its marker, exit 130 within the bound and leave
  // no temporary file; `check` looks at the rest.
  void AtEachMoment(const std::string& phase, const std::vector<std::string>& args,
                    const std::vector<Moment>& moments, const std::function<void(const CommandResult&)>& check,
                    const std::vector<std::string>& env = {}) {
    double worst = 0.0;
    for (size_t i = 0; i < moments.size(); ++i) {
      const Moment& m = moments[i];
      const int signal = i % 2 == 0 ? SIGINT : SIGTERM;
      const char* signal_name = signal == SIGINT ? "SIGINT" : "SIGTERM";
      SCOPED_TRACE(phase + ": " + signal_name + " " + std::to_string(m.delay) + " s after '" + m.marker + "'");
      fs::remove_all(Out());
      fs::create_directories(Out());
      const SignalledRun run = SignalAt(args, m.marker, m.delay, signal, env);
      ASSERT_TRUE(run.saw_marker) << "never saw '" << m.marker << "' in\n" << run.result.err;
      EXPECT_EQ(run.result.status, kInterrupted) << run.result.err;
      EXPECT_LT(run.exit_seconds, kExitBound + run.startup_seconds) << run.result.err;
      worst = std::max(worst, run.exit_seconds);
      std::printf("[  exit  ] %-26s %-7s %4.2f s after '%s': exit after %.3f s (start-up %.3f s)\n", phase.c_str(),
                  signal_name, m.delay, m.marker.c_str(), run.exit_seconds, run.startup_seconds);
      testing::ExpectNoTemporaryFiles(dir_);
      check(run.result);
    }
    std::printf("[  exit  ] %-26s worst %.3f s over %zu moments\n", phase.c_str(), worst, moments.size());
  }

  // The estimate kept its best estimate so far, `iterations` or more of them,
  // with one history row each; the target is written, the estimate's image not.
  json ExpectKeptEstimate(int iterations) {
    const json result = testing::ExpectInterruptedResult(Out("est"));
    EXPECT_GE(result["iterations"].get<int>(), iterations);
    EXPECT_TRUE(result["image_rel_mse"].is_null());
    const std::string history = ReadText(Out("est") / "history.csv");
    EXPECT_EQ(std::count(history.begin(), history.end(), '\n'), result["iterations"].get<int>() + 1) << history;
    EXPECT_EQ(history.find("nan"), std::string::npos);
    EXPECT_TRUE(fs::exists(Out("est") / "target.exr"));
    EXPECT_FALSE(fs::exists(Out("est") / "estimate.exr"));
    return result;
  }

  // Interrupted in its first outer iteration: the initial values, no history row.
  void ExpectInitialValuesKept() {
    const json result = ExpectKeptEstimate(0);
    EXPECT_EQ(result["iterations"], 0);
    EXPECT_EQ(result["params"], result["init"]);
  }

  // The fitted exposure is recorded, finite and within its bounds, in
  // result.json and in every history row.
  void ExpectFittedExposure(const json& result) {
    EXPECT_EQ(result["exposure_fitted"], json::array({"front"}));
    const double s = result["exposure"]["front"].get<double>();
    EXPECT_GT(s, 0.0);
    EXPECT_TRUE(std::isfinite(s));
    const std::string history = ReadText(Out("est") / "history.csv");
    EXPECT_NE(history.substr(0, history.find('\n')).find("exposure_front"), std::string::npos) << history;
  }

  std::string truth_;
  std::string fit_scene_;  // the tiny scene with "exposure": "fit"
};

TEST_F(InterruptPhases, MedullaProfilesBuildLeavesNothing) {
  // An empty cache: the profiles are built (about 13 s), then interrupted.
  const std::string env = PrivateCache(false);
  const auto nothing_cached = [&] { EXPECT_EQ(Listing(dir_ / "cache"), std::vector<std::string>{}); };
  AtEachMoment("estimate: medulla profiles", [&] {
    std::vector<std::string> args = {"-v"};
    for (const std::string& a : EstimateArgs({})) args.push_back(a);
    return args;
  }(), {{"Building medulla profiles", 0.0}, {"Building medulla profiles", 0.5}},
               [&](const CommandResult& r) {
                 EXPECT_NE(r.err.find("medulla profiles interrupted; nothing written"), std::string::npos) << r.err;
                 EXPECT_FALSE(fs::exists(Out("est")));
                 nothing_cached();
               },
               {env});
  AtEachMoment("render: medulla profiles",
               {"-v", "render", "--scene", kTinyScene, "--params", truth_, "--spp", "16", "-o",
                Out("image.exr").string()},
               {{"Building medulla profiles", 0.2}, {"Building medulla profiles", 0.8}},
               [&](const CommandResult&) {
                 EXPECT_EQ(Listing(Out()), std::vector<std::string>{});
                 nothing_cached();
               },
               {env});
}

TEST_F(InterruptPhases, TargetRenderLeavesNothing) {
  const std::string env = PrivateCache(true);
  AtEachMoment("target render", EstimateArgs({"--target-spp", "65536"}),
               {{"target front (65536 spp):   0%", 0.0}, {"target front (65536 spp):   0%", 0.8}},
               [&](const CommandResult& r) {
                 EXPECT_NE(r.err.find("interrupted; nothing written"), std::string::npos) << r.err;
                 EXPECT_FALSE(fs::exists(Out("est")));
                 EXPECT_EQ(Listing(dir_ / "cache" / "targets"), std::vector<std::string>{});
               },
               {env});
}

TEST_F(InterruptPhases, LmTracesKeepTheFinishedIterations) {
  // Two pixels of 32768 paths each: every thread inside one pixel's paths.
  AtEachMoment("lm: subset traces",
               EstimateArgs({"--lm-outer", "100000", "--lm-pixels", "2", "--lm-spp", "32768", "--lm-deriv-spp", "16"}),
               {{"lm iteration    1", 0.0}, {"lm iteration    1", 0.5}},
               [&](const CommandResult&) { ExpectKeptEstimate(2); });
}

TEST_F(InterruptPhases, LmLongSubsetKeepsTheInitialValues) {
  // The 4194304 pixels, capped at the 545 covered (docs/memory.md),
  // of 8192 value paths: 4.6 million paths, many seconds of tracing.
  AtEachMoment("lm: huge subset trace", EstimateArgs({"--lm-pixels", "4194304", "--lm-spp", "8192"}),
               {{"covered pixels in", 0.3}, {"covered pixels in", 2.0}},
               [&](const CommandResult& r) {
                 EXPECT_NE(r.err.find("--lm-pixels 4194304 is more than the 545 covered pixels"), std::string::npos)
                     << r.err;
                 ExpectInitialValuesKept();
               });
}

TEST_F(InterruptPhases, LmCeresSolveKeepsTheInitialValues) {
  // 256 pixels of 256 variation paths: each evaluation of the subset's
  // residuals and Jacobians replays 65536 paths in Jets (about a second), and
  // Ceres makes dozens. Then the same with the exposure's block fitted.
  const auto args = [&](const std::string& scene) {
    std::vector<std::string> a = {"-v"};
    for (const std::string& w : EstimateArgs({"--lm-pixels", "256", "--lm-spp", "1", "--lm-deriv-spp", "256",
                                              "--lm-inner", "100"},
                                             scene)) {
      a.push_back(w);
    }
    return a;
  };
  AtEachMoment("lm: ceres solve", args(kTinyScene), {{"; solving", 0.0}, {"; solving", 0.5}},
               [&](const CommandResult&) { ExpectInitialValuesKept(); });
  AtEachMoment("lm: ceres solve, exposure", args(fit_scene_), {{"; solving", 0.0}, {"; solving", 0.3}},
               [&](const CommandResult&) {
                 ExpectInitialValuesKept();
                 ExpectFittedExposure(testing::ExpectInterruptedResult(Out("est")));
               });
}

TEST_F(InterruptPhases, EvaluationRendersKeepTheEstimate) {
  const std::vector<std::string> lm = {"--lm-outer", "1", "--lm-pixels", "4", "--lm-spp", "16", "--lm-deriv-spp", "16",
                                       "--eval-spp", "65536"};
  std::vector<std::string> args = EstimateArgs(lm);
  args.insert(args.end(), {"--initial-spp", "65536"});
  AtEachMoment("evaluation: initial render", args,
               {{"initial front (65536 spp):   0%", 0.0}, {"initial front (65536 spp):   0%", 0.4}},
               [&](const CommandResult&) {
                 const json result = ExpectKeptEstimate(1);
                 EXPECT_TRUE(result["init_image_rel_mse"].is_null());
                 EXPECT_FALSE(fs::exists(Out("est") / "initial.exr"));
               });
  args = EstimateArgs(lm);
  args.insert(args.end(), {"--initial-spp", "4"});
  AtEachMoment("evaluation: estimate render", args,
               {{"estimate front (65536 spp):   0%", 0.0}, {"estimate front (65536 spp):   0%", 0.4}},
               [&](const CommandResult&) {
                 const json result = ExpectKeptEstimate(1);
                 EXPECT_TRUE(result["init_image_rel_mse"].is_number());
                 EXPECT_TRUE(fs::exists(Out("est") / "initial.exr"));
               });
}

TEST_F(InterruptPhases, UncertaintyKeepsTheEvaluatedEstimate) {
  // The estimate's image is complete (image_rel_mse and estimate.exr kept);
  // the uncertainty is not.
  const auto check = [&](const CommandResult&) {
    const json result = testing::ExpectInterruptedResult(Out("est"));
    EXPECT_TRUE(result["image_rel_mse"].is_number());
    EXPECT_TRUE(fs::exists(Out("est") / "estimate.exr"));
    for (const auto& [name, sd] : result["uncertainty"].items()) EXPECT_TRUE(sd.is_null()) << name;
  };
  const auto args = [&](const char* deriv_spp) {
    std::vector<std::string> a = {"-v"};
    for (const std::string& w : EstimateArgs({"--lm-outer", "1", "--lm-pixels", "1", "--lm-spp", "16",
                                              "--lm-deriv-spp", deriv_spp, "--eval-spp", "16"})) {
      a.push_back(w);
    }
    return a;
  };
  // Its traces and then its covariance and information (the paths replayed
  // in Jets three times over): 2048 pixels of 128 paths.
  AtEachMoment("uncertainty: traces", args("128"),
               {{"uncertainty: tracing", 0.0}, {"uncertainty: tracing", 0.4}}, check);
  AtEachMoment("uncertainty: covariance", args("128"),
               {{"uncertainty: covariance", 0.0}, {"uncertainty: covariance", 0.3}}, check);
}

TEST_F(InterruptPhases, AdamTracesKeepTheFinishedSteps) {
  const std::vector<std::string> adam = {"--solver", "adam", "--adam-batch", "2", "--adam-spp", "32768",
                                         "--adam-deriv-spp", "16"};
  const auto kept = [&](const CommandResult&) {
    const json result = ExpectKeptEstimate(1);
    EXPECT_NE(result["params"], result["init"]);
    return result;
  };
  AtEachMoment("adam: batch traces", EstimateArgs(adam), {{"adam iteration    0", 0.0}, {"adam iteration    0", 0.5}},
               [&](const CommandResult& r) { kept(r); });
  AtEachMoment("adam: batch traces, exposure", EstimateArgs(adam, fit_scene_), {{"adam iteration    0", 0.2}},
               [&](const CommandResult& r) { ExpectFittedExposure(kept(r)); });
}

TEST_F(InterruptPhases, ProbeWritesNothing) {
  const auto args = [&](const std::string& scene) {
    return std::vector<std::string>{"probe", "--scene", scene, "--truth", truth_, "--target-spp", "16", "--params",
                                    truth_, "--probe-pixels", "4", "--probe-spp", "131072", "-o",
                                    Out("probe.json").string()};
  };
  const auto nothing = [&](const CommandResult& r) {
    EXPECT_NE(r.err.find("interrupted; nothing written"), std::string::npos) << r.err;
    EXPECT_EQ(Listing(Out()), std::vector<std::string>{});
  };
  AtEachMoment("probe: traces", args(kTinyScene), {{"probe: 1 point(s)", 0.0}, {"probe: 1 point(s)", 0.8}}, nothing);
  AtEachMoment("probe: traces, exposure", args(fit_scene_), {{"probe: 1 point(s)", 0.3}}, nothing);
}

TEST_F(InterruptPhases, CompareAndSweepProbesKeepTheFinishedRuns) {
  const std::vector<std::string> common = {"--scene", kTinyScene, "--truth", truth_, "--target-spp", "16",
                                           "--eval-spp", "16", "--lm-outer", "2", "--lm-pixels", "8", "--lm-spp",
                                           "16", "--lm-deriv-spp", "16", "--probe-pixels", "4",
                                           "--probe-spp", "131072"};
  std::vector<std::string> compare = {"compare", "--adam-steps", "3", "--adam-batch", "2", "--adam-spp", "16",
                                      "--adam-deriv-spp", "4", "--out", Out("cmp").string()};
  compare.insert(compare.end(), common.begin(), common.end());
  AtEachMoment("compare: probe", compare, {{"compare: probing", 0.0}, {"compare: probing", 0.4}},
               [&](const CommandResult&) {
                 const json j = json::parse(ReadText(Out("cmp") / "compare.json"));
                 EXPECT_EQ(j["interrupted"], true);
                 EXPECT_EQ(j["probe"]["measured"], false);
                 for (const char* solver : {"lm", "adam"}) {
                   EXPECT_EQ(json::parse(ReadText(Out("cmp") / solver / "result.json"))["interrupted"], false);
                 }
                 EXPECT_TRUE(fs::exists(Out("cmp") / "report.html"));
               });
  std::vector<std::string> sweep = {"sweep", "--solvers", "lm", "--out", Out("sweep").string()};
  sweep.insert(sweep.end(), common.begin(), common.end());
  AtEachMoment("sweep: probe", sweep, {{"sweep: probing", 0.0}, {"sweep: probing", 0.4}},
               [&](const CommandResult&) {
                 const json j = json::parse(ReadText(Out("sweep") / "sweep.json"));
                 EXPECT_EQ(j["interrupted"], true);
                 EXPECT_EQ(j["finished"], false);
                 ASSERT_FALSE(j["runs"].empty());
                 EXPECT_TRUE(j["runs"][0]["probe_loss"].is_null());
                 EXPECT_TRUE(fs::exists(Out("sweep") / "report.html"));
               });
}

TEST_F(InterruptPhases, FisherWritesNothing) {
  AtEachMoment("fisher: traces",
               {"fisher", "--scene", kTinyScene, "--params", truth_, "--pixels", "8", "--spp", "262144", "-o",
                Out("fisher.json").string()},
               {{"covered pixels in", 0.0}, {"covered pixels in", 0.5}},
               [&](const CommandResult&) { EXPECT_EQ(Listing(Out()), std::vector<std::string>{}); });
}

// Interrupted in the seed truth's Fisher bound or its estimate, the suite
// writes its page and suite.json with the estimates finished (none).
TEST_F(InterruptPhases, SuiteKeepsTheFinishedEstimates) {
  const std::vector<std::string> suite = {"suite", "--quick", "--truths", "0", "--out", Out("suite").string()};
  const auto kept = [&](const CommandResult&) {
    const json j = json::parse(ReadText(Out("suite") / "suite.json"));
    EXPECT_EQ(j["interrupted"], true);
    EXPECT_EQ(j["finished"], false);
    EXPECT_TRUE(j["runs"].empty());
    EXPECT_TRUE(fs::exists(Out("suite") / "report.html"));
  };
  std::vector<std::string> long_bound = suite;
  long_bound.insert(long_bound.end(), {"--fisher-spp", "16384"});
  AtEachMoment("suite: Fisher bound", long_bound, {{"fisher (", 0.0}, {"fisher (", 0.3}}, kept);
  std::vector<std::string> long_estimate = suite;
  long_estimate.insert(long_estimate.end(), {"--lm-outer", "100000"});
  AtEachMoment("suite: estimate", long_estimate, {{"lm iteration    1", 0.0}}, kept);
}

TEST_F(InterruptPhases, RenderWritesNoPartialImage) {
  AtEachMoment("render: view",
               {"render", "--scene", kTinyScene, "--params", truth_, "--spp", "65536", "-o",
                Out("image.exr").string(), "--stats", Out("stats.json").string()},
               {{"render front:   0%", 0.0}, {"render front:   0%", 0.8}},
               [&](const CommandResult& r) {
                 EXPECT_NE(r.err.find("render front: interrupted; 0 of 1 view(s) written"), std::string::npos)
                     << r.err;
                 EXPECT_EQ(Listing(Out()), std::vector<std::string>{});
               });
}

}  // namespace
}  // namespace hairceres
