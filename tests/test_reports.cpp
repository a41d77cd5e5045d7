// The report commands end to end on the tiny scene (tests/scenes/tiny.json),
// with short runs: `compare` and `sweep` write a well-formed, self-contained
// report.html (every file it references exists and is not empty; headless
// Chromium, which scripts/quickstart.sh test installs, loads it), compare.json
// and sweep.json follow their schemas, and Ctrl-C keeps what finished. The
// HTML checker itself is tested on pages it must reject.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cost/parameter_block.h"
#include "report_check.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::ReadText;

using testing::kTinyScene;

// Free: eta, kappa, sigma_c_a (the tiny scene's best determined); started
// away from the truth.
std::string WriteCommonInputs(const fs::path& dir) {
  FurParams<double> init = SeedTruth();
  init[3] = 1.4;   // eta
  init[5] = 0.6;   // kappa
  init[6] = 2.0;   // sigma_c_a
  std::ofstream(dir / "truth.json") << FurParamsToJson(SeedTruth()).dump();
  std::ofstream(dir / "init.json") << FurParamsToJson(init).dump();
  return "--scene " + kTinyScene + " --truth " + (dir / "truth.json").string() + " --init " +
         (dir / "init.json").string() +
         " --fix alpha,beta_m,beta_n,l,sigma_m_s,sigma_m_a,g --threads 2 --target-spp 512 --eval-spp 128";
}

// Short runs of both solvers (a few seconds each).
const char* const kShortRuns =
    " --lm-outer 6 --lm-pixels 64 --lm-spp 32 --lm-deriv-spp 64 --adam-steps 40 --adam-batch 16 --adam-spp 128"
    " --adam-deriv-spp 32 --adam-lr 0.02";

// Every src/href of the page: a relative path to a non-empty file beside it
// (no network, no absolute paths), or an in-page anchor.
void ExpectSelfContained(const fs::path& page) {
  const std::string html = ReadText(page);
  const testing::HtmlCheck check = testing::CheckHtml(html);
  EXPECT_TRUE(check.problems.empty()) << check.problems.front();
  EXPECT_EQ(std::count(check.elements.begin(), check.elements.end(), "html"), 1);
  EXPECT_EQ(std::count(check.elements.begin(), check.elements.end(), "body"), 1);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_FALSE(check.references.empty());
  for (const std::string& ref : check.references) {
    if (ref.rfind("#", 0) == 0) continue;
    EXPECT_EQ(ref.find("://"), std::string::npos) << ref;
    EXPECT_NE(ref.front(), '/') << ref;
    const fs::path file = page.parent_path() / ref;
    ASSERT_TRUE(fs::is_regular_file(file)) << ref;
    EXPECT_GT(fs::file_size(file), 0u) << ref;
  }
}

// Why a browser test skips: only where no Chromium could be installed
// (scripts/quickstart.sh test installs Debian's chromium package).
const char* const kNoChromium =
    "no chromium, chromium-browser or google-chrome on PATH: this machine could not install Debian's chromium "
    "package (scripts/quickstart.sh test installs it), so the page is not loaded in a browser";

std::string ChromiumPath() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string probe = std::string("command -v ") + name + " >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return name;
  }
  return "";
}

// Headless Chromium loads the page from disk without errors: a copy of it
// with a script that records load errors and undecoded images on the root
// element, read back from the DOM Chromium dumps after the load event.
void ExpectChromiumLoads(const fs::path& page, const std::string& heading, int expected_images) {
  const std::string chromium = ChromiumPath();
  if (chromium.empty()) GTEST_SKIP() << kNoChromium;
  const fs::path dir = page.parent_path();
  const std::string recorder =
      "<script>window.addEventListener('error',function(e){var r=document.documentElement;"
      "r.setAttribute('data-errors',(r.getAttribute('data-errors')||'')+' '+(e.message||(e.target&&"
      "(e.target.src||e.target.href))));},true);window.addEventListener('load',function(){var bad=[];"
      "for(var i=0;i<document.images.length;++i){var m=document.images[i];if(!m.complete||m.naturalWidth==0)"
      "bad.push(m.getAttribute('src'));}var r=document.documentElement;r.setAttribute('data-broken-images',"
      "bad.join(' '));r.setAttribute('data-images',String(document.images.length));});</script>";
  std::string html = ReadText(page);
  const size_t head = html.find("<head>");
  ASSERT_NE(head, std::string::npos);
  html.insert(head + 6, recorder);
  const fs::path copy = dir / "chromium_check.html", profile = dir / "chromium-profile";
  std::ofstream(copy) << html;
  // A new, empty profile each time. As root Chromium needs --no-sandbox; the
  // networking and update flags keep it from reaching out (on a closed network
  // its refused connections can hang it), and timeout(1) bounds it.
  fs::remove_all(profile);
  fs::create_directories(profile);
  const int kSeconds = 120;
  const std::string cmd = "timeout -k 10 " + std::to_string(kSeconds) + " " + chromium +
                          " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                          " --disable-background-networking --disable-component-update --disable-sync"
                          " --user-data-dir=" + profile.string() +
                          " --virtual-time-budget=5000 --dump-dom file://" + fs::absolute(copy).string() + " >" +
                          (dir / "dom.html").string() + " 2>" + (dir / "chromium.err").string();
  const int raw = std::system(cmd.c_str());
  const int status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  const std::string dom = ReadText(dir / "dom.html"), err = ReadText(dir / "chromium.err");
  const std::string root = dom.substr(0, dom.find('>', dom.find("<html")));
  for (const fs::path& p : {copy, profile, dir / "dom.html", dir / "chromium.err"}) fs::remove_all(p);
  const std::string err_tail = err.substr(err.size() > 2000 ? err.size() - 2000 : 0);
  ASSERT_NE(status, 124) << chromium << " did not finish in " << kSeconds << " s; its stderr ends:\n" << err_tail;
  ASSERT_EQ(status, 0) << chromium << " failed; its stderr ends:\n" << err_tail;
  EXPECT_NE(dom.find(heading), std::string::npos) << dom.substr(0, 500);
  EXPECT_NE(dom.find("<svg"), std::string::npos);
  EXPECT_NE(root.find("data-broken-images=\"\""), std::string::npos) << root;
  // The attributes the script set on <html> (the script's own text names them too).
  EXPECT_EQ(root.find("data-errors"), std::string::npos) << root;
  const size_t images = root.find("data-images=\"");
  ASSERT_NE(images, std::string::npos);
  EXPECT_EQ(std::atoi(root.c_str() + images + 13), expected_images);
}

using testing::ExpectNoTemporaryFiles;

void ExpectParamsObject(const json& j, const std::string& what) {
  ASSERT_TRUE(j.is_object()) << what;
  EXPECT_EQ(j.size(), size_t(kNumFurParams)) << what;
  for (const std::string_view name : kFurParamNames) {
    EXPECT_TRUE(j[std::string(name)].is_number()) << what << "." << name;
  }
}

// The tests of one report command's outputs share one run of it, made once
// per process on first use (Command::Args gives its arguments, writing inputs
// into the folder it is given; the output goes to out/ there); the folder goes
// when the suite ends.
template <typename Command>
class SharedRunTest : public ::testing::Test {
 protected:
  static const testing::CommandResult& Run() {
    if (!result_) {
      dir_ = fs::path(::testing::TempDir()) / ("hairceres_" + std::string(Command::kName) + "_" + std::to_string(::getpid()));
      fs::remove_all(dir_);
      fs::create_directories(dir_);
      result_ = testing::RunCli(Command::Args(dir_) + " --out " + (dir_ / "out").string(), dir_);
    }
    return *result_;
  }
  static void TearDownTestSuite() {
    if (result_) fs::remove_all(dir_);
    result_.reset();
  }
  static fs::path Out() { return dir_ / "out"; }

  static inline fs::path dir_;
  static inline std::optional<testing::CommandResult> result_;
};

struct CompareCommand {
  static constexpr const char* kName = "CompareReport";
  static std::string Args(const fs::path& dir) {
    return "compare " + WriteCommonInputs(dir) + kShortRuns + " --probe-pixels 256 --probe-spp 64 --time-budget 60";
  }
};
using CompareReport = SharedRunTest<CompareCommand>;

TEST_F(CompareReport, CompareJsonFollowsItsSchemaAndThePageIsSelfContained) {
  ASSERT_EQ(Run().status, 0) << Run().err;
  const json j = json::parse(ReadText(Out() / "compare.json"));
  EXPECT_EQ(j["interrupted"], false);
  EXPECT_EQ(j["seed"], 1);
  EXPECT_TRUE(j["probe"]["measured"].get<bool>());
  ASSERT_TRUE(j["loss_levels"].is_array());
  EXPECT_FALSE(j["loss_levels"].empty());
  for (const char* solver : {"lm", "adam"}) {
    SCOPED_TRACE(solver);
    const json& s = j["solvers"][solver];
    ExpectParamsObject(s["params"], "params");
    ExpectParamsObject(s["errors"], "errors");
    ExpectParamsObject(s["relative_errors"], "relative_errors");
    ASSERT_TRUE(s["uncertainty"].is_object());
    EXPECT_GE(s["image_rel_mse"].get<double>(), 0.0);
    EXPECT_GT(s["wall_seconds"].get<double>(), 0.0);
    EXPECT_GE(s["param_rms_error"].get<double>(), 0.0);
    EXPECT_EQ(s["interrupted"], false);
    EXPECT_TRUE(s["final_loss"].is_number());
    // The result files it names, whose parameters it repeats.
    const json result = json::parse(ReadText(Out() / s["result"].get<std::string>()));
    EXPECT_EQ(result["params"], s["params"]);
    EXPECT_EQ(result["solver"], solver);
    EXPECT_TRUE(fs::is_regular_file(Out() / s["history"].get<std::string>()));
    // Errors are estimate minus truth.
    EXPECT_DOUBLE_EQ(s["errors"]["eta"].get<double>(),
                     s["params"]["eta"].get<double>() - result["truth"]["eta"].get<double>());
    ASSERT_EQ(s["time_to_loss"].size(), j["loss_levels"].size());
    double previous = 0.0;
    for (size_t k = 0; k < s["time_to_loss"].size(); ++k) {
      const json& t = s["time_to_loss"][k];
      EXPECT_EQ(t["loss"], j["loss_levels"][k]);
      if (t["seconds"].is_null()) continue;
      // Lower levels take at least as long, and no longer than the run.
      EXPECT_GE(t["seconds"].get<double>(), previous);
      EXPECT_LE(t["seconds"].get<double>(), s["wall_seconds"].get<double>());
      previous = t["seconds"].get<double>();
    }
    EXPECT_EQ(s["trajectory"]["seconds"].size(), s["trajectory"]["loss"].size());
    EXPECT_EQ(s["trajectory"]["seconds"].front(), 0.0);
    EXPECT_NE(j["commands"][solver].get<std::string>().find("--solver " + std::string(solver)), std::string::npos);
  }
  // Both start from the same estimate, measured the same way.
  EXPECT_EQ(j["solvers"]["lm"]["initial_loss"], j["solvers"]["adam"]["initial_loss"]);
  EXPECT_EQ(j["solvers"]["lm"]["trajectory"]["loss"].back(), j["solvers"]["lm"]["final_loss"]);
  EXPECT_EQ(j["adam_final_loss"], j["solvers"]["adam"]["final_loss"]);
  ASSERT_TRUE(j["adam_time_to_final_loss"].is_number());
  // Null when LM never reaches that loss, or starts below it (Adam ended
  // above the initial loss: no time to compare).
  if (j["lm_time_to_adam_final_loss"].is_number() && j["lm_time_to_adam_final_loss"].get<double>() > 0.0) {
    EXPECT_DOUBLE_EQ(j["lm_speedup_at_adam_final_loss"].get<double>(),
                     j["adam_time_to_final_loss"].get<double>() / j["lm_time_to_adam_final_loss"].get<double>());
  } else {
    EXPECT_TRUE(j["lm_speedup_at_adam_final_loss"].is_null());
  }
  EXPECT_NE(j["commands"]["compare"].get<std::string>().find("hairceres compare"), std::string::npos);

  ExpectSelfContained(Out() / "report.html");
  ExpectNoTemporaryFiles(Out());
  const std::string html = ReadText(Out() / "report.html");
  // The image grid with its error maps and colour bar, the table, the commands.
  for (const char* part : {"lm/estimate.png", "adam/estimate.png", "error_initial.png", "error_lm.png",
                           "error_adam.png", "linearGradient", "sigma_c_a", "hairceres --solver adam",
                           "Effects simulated", "no simulated effect shows them"}) {
    EXPECT_NE(html.find(part), std::string::npos) << part;
  }
}

// Separate, so that without Chromium the test reports a skip, not a pass.
TEST_F(CompareReport, ChromiumLoadsThePage) {
  if (ChromiumPath().empty()) GTEST_SKIP() << kNoChromium;
  ASSERT_EQ(Run().status, 0) << Run().err;
  // target, initial, two estimates and three error maps.
  ExpectChromiumLoads(Out() / "report.html", "Adam against LM", 7);
}

// A small sweep: two LM points, one Adam point and the paper's Adam, 2 s of
// estimation each at most.
// Three seeds: each solver once per seed, the medians and the headline.
struct CompareSeedsCommand {
  static constexpr const char* kName = "CompareSeedsReport";
  static std::string Args(const fs::path& dir) {
    return "compare " + WriteCommonInputs(dir) + kShortRuns +
           " --probe-pixels 128 --probe-spp 32 --probe-points 12 --time-budget 60 --seeds 1,2,3";
  }
};
using CompareSeedsReport = SharedRunTest<CompareSeedsCommand>;

TEST_F(CompareSeedsReport, EverySeedIsRunAndTheHeadlineIsTheMedianAtAdamsMedianFinalLoss) {
  ASSERT_EQ(Run().status, 0) << Run().err;
  const json j = json::parse(ReadText(Out() / "compare.json"));
  EXPECT_EQ(j["seeds"], json::array({1, 2, 3}));
  ASSERT_EQ(j["runs"].size(), 3u);
  std::vector<double> adam_finals;
  for (size_t k = 0; k < 3; ++k) {
    const json& run = j["runs"][k];
    EXPECT_EQ(run["seed"], k + 1);
    for (const char* solver : {"lm", "adam"}) {
      const json& s = run["solvers"][solver];
      const std::string folder = "seed" + std::to_string(k + 1) + "/" + solver;
      EXPECT_EQ(s["result"], folder + "/result.json");
      const json result = json::parse(ReadText(Out() / s["result"].get<std::string>()));
      EXPECT_EQ(result["settings"]["seed"], k + 1);
      EXPECT_EQ(result["params"], s["params"]);
      EXPECT_EQ(s["trajectory"]["param_rms_error"].size(), s["trajectory"]["seconds"].size());
      EXPECT_NE(j["commands"][folder].get<std::string>().find("--seed " + std::to_string(k + 1)), std::string::npos);
    }
    adam_finals.push_back(run["solvers"]["adam"]["final_loss"].get<double>());
  }
  // The seeds' runs differ (their own subsets and paths).
  EXPECT_NE(j["runs"][0]["solvers"]["lm"]["params"], j["runs"][1]["solvers"]["lm"]["params"]);
  std::sort(adam_finals.begin(), adam_finals.end());
  const json& headline = j["lm_speedup"];
  EXPECT_DOUBLE_EQ(headline["level"].get<double>(), adam_finals[1]);
  ASSERT_EQ(headline["per_seed"].size(), 3u);
  std::vector<double> speedups;
  for (const json& one : headline["per_seed"]) {
    if (one["lm_seconds"].is_number() && one["lm_seconds"].get<double>() > 0.0) {
      const double adam = one["adam_seconds"].is_number() ? one["adam_seconds"].get<double>() : 60.0;
      EXPECT_DOUBLE_EQ(one["speedup"].get<double>(), adam / one["lm_seconds"].get<double>());
      EXPECT_EQ(one["lower_bound"], one["adam_seconds"].is_null());
    }
    if (one["speedup"].is_number()) speedups.push_back(one["speedup"].get<double>());
  }
  if (!speedups.empty()) {
    std::sort(speedups.begin(), speedups.end());
    const size_t n = speedups.size();
    EXPECT_DOUBLE_EQ(headline["median"].get<double>(),
                     n % 2 ? speedups[n / 2] : 0.5 * (speedups[n / 2 - 1] + speedups[n / 2]));
  }
  EXPECT_TRUE(j["lm_speedup_param_error"].is_object());
  // The levels: fractions of the initial loss and multiples of the truth's.
  EXPECT_TRUE(j["probe"]["truth_loss"].is_number());
  ASSERT_EQ(j["speedups"].size(), j["loss_levels"].size());
  bool truth_level = false;
  for (const json& s : j["speedups"]) {
    truth_level = truth_level || s["label"].get<std::string>().find("x truth") != std::string::npos;
    EXPECT_EQ(s["per_seed"].size(), 3u);
  }
  EXPECT_TRUE(truth_level);
  ExpectSelfContained(Out() / "report.html");
  ExpectNoTemporaryFiles(Out());
  const std::string html = ReadText(Out() / "report.html");
  for (const char* part : {"LM, median", "Adam, median", "seed3/adam/result.json"}) {
    EXPECT_NE(html.find(part), std::string::npos) << part;
  }
  // Each headline is a speed-up, or says that Adam ended no better than the
  // start (on the tiny scene its three steps may not move the parameters closer).
  for (const char* key : {"lm_speedup", "lm_speedup_param_error"}) {
    const json& h = j[key];
    bool all_at_start = true;
    for (const json& one : h["per_seed"]) {
      all_at_start = all_at_start && one["lm_seconds"].is_number() && one["lm_seconds"].get<double>() == 0.0;
      if (all_at_start) {
        EXPECT_TRUE(one["speedup"].is_null()) << key;
      }
    }
    EXPECT_EQ(h["at_start"].get<bool>(), all_at_start) << key;
  }
  EXPECT_EQ(html.find("times sooner than Adam") != std::string::npos,
            !(j["lm_speedup"]["at_start"].get<bool>() && j["lm_speedup_param_error"]["at_start"].get<bool>()));
  EXPECT_EQ(html.find("is no lower than the start's") != std::string::npos,
            j["lm_speedup"]["at_start"].get<bool>() || j["lm_speedup_param_error"]["at_start"].get<bool>());
  EXPECT_GT(fs::file_size(Out() / "probe_loss.svg"), 0u);
}

TEST_F(CompareSeedsReport, ChromiumLoadsThePage) {
  if (ChromiumPath().empty()) GTEST_SKIP() << "chromium is not installed";
  ASSERT_EQ(Run().status, 0) << Run().err;
  // The first seed's target, initial, two estimates and three error maps.
  ExpectChromiumLoads(Out() / "report.html", "Adam against LM", 7);
}

struct SweepCommand {
  static constexpr const char* kName = "SweepReport";
  static std::string Args(const fs::path& dir) {
    return "sweep " + WriteCommonInputs(dir) +
           " --lm-outer 4 --lm-pixels 32 --lm-spp 16 --lm-deriv-spp 32,64 --adam-batch 16 --adam-spp 64 --adam-deriv-spp 16"
           " --adam-lr 0.02 --run-budget 2 --probe-pixels 64 --probe-spp 16";
  }
};
using SweepReport = SharedRunTest<SweepCommand>;

TEST_F(SweepReport, SweepJsonFollowsItsSchemaMarksTheParetoFrontsAndThePageIsSelfContained) {
  ASSERT_EQ(Run().status, 0) << Run().err;
  const json j = json::parse(ReadText(Out() / "sweep.json"));
  EXPECT_EQ(j["interrupted"], false);
  EXPECT_EQ(j["finished"], true);
  EXPECT_EQ(j["run_budget"], 2.0);
  ASSERT_EQ(j["runs"].size(), 4u);
  const std::vector<std::string> ids = {"lm_p32_s16_d32", "lm_p32_s16_d64", "adam_b16_s64_d16", "adam_b16_s8192_d128"};
  for (size_t i = 0; i < ids.size(); ++i) {
    const json& r = j["runs"][i];
    SCOPED_TRACE(ids[i]);
    EXPECT_EQ(r["id"], ids[i]);
    EXPECT_EQ(r["paper"], i == 3);
    EXPECT_EQ(r["done"], true);
    EXPECT_EQ(r["solver"], i < 2 ? "lm" : "adam");
    EXPECT_EQ(r["settings"].size(), 3u);
    EXPECT_GT(r["wall_seconds"].get<double>(), 0.0);
    EXPECT_LE(r["wall_seconds"].get<double>(), 2.0 + 30.0);  // the budget, give or take an iteration
    EXPECT_GE(r["image_rel_mse"].get<double>(), 0.0);
    EXPECT_TRUE(r["probe_loss"].is_number());
    EXPECT_GE(r["param_rms_error"].get<double>(), 0.0);
    const json result = json::parse(ReadText(Out() / r["result"].get<std::string>()));
    EXPECT_EQ(result["solver"], r["solver"]);
    EXPECT_EQ(result["wall_seconds"], r["wall_seconds"]);
    EXPECT_NE(r["command"].get<std::string>().find("--out " + (Out() / "runs" / ids[i]).string()), std::string::npos);
  }
  // Each front holds exactly the runs no other run beats in both time and error.
  for (const auto& [front_key, error_key] : {std::pair<std::string, std::string>{"pareto_image", "probe_loss"},
                                             {"pareto_params", "param_rms_error"}}) {
    SCOPED_TRACE(front_key);
    std::set<std::string> front;
    for (const json& id : j[front_key]) front.insert(id.get<std::string>());
    EXPECT_FALSE(front.empty());
    for (const json& a : j["runs"]) {
      bool dominated = false;
      for (const json& b : j["runs"]) {
        const double ta = a["wall_seconds"], tb = b["wall_seconds"], ea = a[error_key], eb = b[error_key];
        dominated = dominated || (tb <= ta && eb <= ea && (tb < ta || eb < ea));
      }
      EXPECT_EQ(front.count(a["id"].get<std::string>()) == 1, !dominated) << a["id"];
      EXPECT_EQ(a[front_key].get<bool>(), !dominated) << a["id"];
    }
    const std::string corner_key = front_key == "pareto_image" ? "image" : "params";
    EXPECT_EQ(j["front_corners"][corner_key]["fastest"], j[front_key].front());
    EXPECT_EQ(j["front_corners"][corner_key]["most_accurate"], j[front_key].back());
  }

  ExpectSelfContained(Out() / "report.html");
  ExpectNoTemporaryFiles(Out());
  const std::string html = ReadText(Out() / "report.html");
  for (const char* part : {"Pareto front", "paper", "adam_b16_s8192_d128", "hairceres sweep"}) {
    EXPECT_NE(html.find(part), std::string::npos) << part;
  }
}

TEST_F(SweepReport, ChromiumLoadsThePage) {
  if (ChromiumPath().empty()) GTEST_SKIP() << kNoChromium;
  ASSERT_EQ(Run().status, 0) << Run().err;
  ExpectChromiumLoads(Out() / "report.html", "Accuracy against time", 0);
}

// `suite --quick`: the tiny scene, the seed truth and two random ones.
struct SuiteCommand {
  static constexpr const char* kName = "SuiteReport";
  static std::string Args(const fs::path&) { return "suite --quick --threads 2"; }
};
using SuiteReport = SharedRunTest<SuiteCommand>;

TEST_F(SuiteReport, SuiteJsonJudgesEachParameterByItsVerdict) {
  ASSERT_EQ(Run().status, 0) << Run().err;
  const json j = json::parse(ReadText(Out() / "suite.json"));
  EXPECT_EQ(j["finished"], true);
  ASSERT_EQ(j["runs"].size(), 3u);  // seed, uniform1, light1; one start
  EXPECT_EQ(j["runs"][0]["truth"], "seed");
  EXPECT_EQ(j["runs"][2]["kind"], "light");
  for (const json& run : j["runs"]) {
    SCOPED_TRACE(run["truth"].get<std::string>());
    EXPECT_GT(run["wall_seconds"].get<double>(), 0.0);
    EXPECT_TRUE(fs::exists(fs::path(run["dir"].get<std::string>()) / "result.json"));
    for (const auto& [name, p] : run["params"].items()) {
      SCOPED_TRACE(name);
      const std::string verdict = p["verdict"];
      if (run["kind"] == "light" && (name == "sigma_c_a" || name == "sigma_m_a")) {
        EXPECT_LE(p["truth"].get<double>(), 1.0);
      }
      const double error = std::abs(p["error_percent_of_range"].get<double>());
      if (verdict != "fixed") {
        // Resolved exactly when the bound's jackknife sd is at most a quarter of it.
        const bool resolved = p["bound_sd_percent"].is_number() &&
                              p["bound_sd_percent"].get<double>() <= 0.25 * p["bound_percent_of_range"].get<double>();
        EXPECT_EQ(p["bound_resolved"], resolved);
      }
      if (p["bound_resolved"] != true) {
        EXPECT_TRUE(p["pass"].is_null());
      } else if (verdict == "determined") {
        EXPECT_EQ(p["pass"], error <= 5.0);
      } else if (verdict == "undetermined") {
        EXPECT_EQ(p["pass"], p["reported_undetermined"]);
      } else {
        EXPECT_TRUE(p["pass"].is_null());
      }
    }
  }
  const std::string html = ReadText(Out() / "report.html");
  EXPECT_TRUE(testing::CheckHtml(html).problems.empty());
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);  // self-contained
  EXPECT_NE(html.find("<svg"), std::string::npos);
}

TEST_F(SuiteReport, ChromiumLoadsThePage) {
  if (ChromiumPath().empty()) GTEST_SKIP() << kNoChromium;
  ASSERT_EQ(Run().status, 0) << Run().err;
  ExpectChromiumLoads(Out() / "report.html", "Accuracy suite", 0);
}

TEST(HtmlChecker, RejectsBadNestingAndUnclosedElements) {
  EXPECT_TRUE(testing::CheckHtml("<!DOCTYPE html><html><body><p>a<br>b<img src='x.png'></p><svg><circle/></svg></body></html>")
                  .problems.empty());
  EXPECT_FALSE(testing::CheckHtml("<html><body><p><b>a</p></b></body></html>").problems.empty());
  EXPECT_FALSE(testing::CheckHtml("<html><body><div></body></html>").problems.empty());
  EXPECT_FALSE(testing::CheckHtml("<html><body><img src=x.png></body></html>").problems.empty());
  EXPECT_FALSE(testing::CheckHtml("<html><body></body></html></html>").problems.empty());
  const testing::HtmlCheck refs = testing::CheckHtml("<a href=\"r.json\">r</a><img src='a.png'/>");
  EXPECT_EQ(refs.references, (std::vector<std::string>{"r.json", "a.png"}));
}

class ReportInterrupt : public testing::CliTest {
 protected:
  // The command line `words` (split at spaces), interrupted once Adam has
  // taken ten steps.
  testing::CommandResult InterruptAdam(const std::string& words) {
    std::vector<std::string> args;
    std::istringstream split(words);
    for (std::string w; split >> w;) args.push_back(w);
    return InterruptAt(args, "adam iteration   10");
  }
};

TEST_F(ReportInterrupt, CompareKeepsTheFinishedRunAndWritesWhatItHas) {
  // LM finishes; Adam (unbounded steps, a long budget) is interrupted.
  const testing::CommandResult r =
      InterruptAdam("compare " + WriteCommonInputs(dir_) +
                    " --lm-outer 4 --lm-pixels 64 --lm-spp 32 --lm-deriv-spp 64 --adam-batch 16 --adam-spp 128"
                    " --adam-deriv-spp 32 --time-budget 600 --out " + (dir_ / "cmp").string());
  EXPECT_EQ(r.status, 130) << r.err;
  const json lm = json::parse(ReadText(dir_ / "cmp" / "lm" / "result.json"));
  EXPECT_EQ(lm["interrupted"], false);
  EXPECT_TRUE(lm["image_rel_mse"].is_number());
  EXPECT_GT(fs::file_size(dir_ / "cmp" / "lm" / "estimate.png"), 0u);
  const json adam = json::parse(ReadText(dir_ / "cmp" / "adam" / "result.json"));
  EXPECT_EQ(adam["interrupted"], true);
  const json j = json::parse(ReadText(dir_ / "cmp" / "compare.json"));
  EXPECT_EQ(j["interrupted"], true);
  EXPECT_EQ(j["solvers"]["lm"]["params"], lm["params"]);
  EXPECT_EQ(j["solvers"]["adam"]["interrupted"], true);
  EXPECT_TRUE(j["lm_speedup_at_adam_final_loss"].is_null());
  ExpectSelfContained(dir_ / "cmp" / "report.html");
  ExpectNoTemporaryFiles(dir_ / "cmp");
}

TEST_F(ReportInterrupt, SweepKeepsTheFinishedRunsAndWritesWhatItHas) {
  // The LM run finishes; the first Adam run (a long budget) is interrupted;
  // the paper's Adam never starts.
  const testing::CommandResult r =
      InterruptAdam("sweep " + WriteCommonInputs(dir_) +
                    " --lm-outer 3 --lm-pixels 32 --lm-spp 16 --lm-deriv-spp 32 --adam-batch 4 --adam-spp 16 --adam-deriv-spp 4"
                    " --run-budget 600 --probe-pixels 32 --probe-spp 8 --out " + (dir_ / "sweep").string());
  EXPECT_EQ(r.status, 130) << r.err;
  const json j = json::parse(ReadText(dir_ / "sweep" / "sweep.json"));
  EXPECT_EQ(j["interrupted"], true);
  ASSERT_EQ(j["runs"].size(), 3u);
  EXPECT_EQ(j["runs"][0]["done"], true);
  EXPECT_TRUE(j["runs"][0]["probe_loss"].is_number());
  EXPECT_EQ(j["runs"][1]["interrupted"], true);
  EXPECT_EQ(j["runs"][1]["done"], false);
  EXPECT_EQ(j["runs"][2]["done"], false);
  EXPECT_EQ(j["pareto_image"], json::array({"lm_p32_s16_d32"}));
  const json lm = json::parse(ReadText(dir_ / "sweep" / "runs" / "lm_p32_s16_d32" / "result.json"));
  EXPECT_EQ(lm["interrupted"], false);
  EXPECT_EQ(json::parse(ReadText(dir_ / "sweep" / "runs" / "adam_b4_s16_d4" / "result.json"))["interrupted"], true);
  EXPECT_FALSE(fs::exists(dir_ / "sweep" / "runs" / "adam_b16_s8192_d128"));
  ExpectSelfContained(dir_ / "sweep" / "report.html");
  ExpectNoTemporaryFiles(dir_ / "sweep");
}

// `hairceres probe`: the common loss at given parameter files and along the
// segment between two, on the tiny scene.
class ProbeCommand : public testing::CliTest {
 protected:
  // The experiment's options of the report tests (probe has no --eval-spp).
  std::string ExperimentArgs() {
    std::string args = WriteCommonInputs(dir_);
    args.erase(args.find(" --eval-spp"));
    return args;
  }
  const std::string kSmallProbe = " --probe-pixels 128 --probe-spp 64";
};

TEST_F(ProbeCommand, MeasuresFilesAndTheSegmentBetweenThemReproducibly) {
  const std::string args = ExperimentArgs() + kSmallProbe;
  const std::string truth = (dir_ / "truth.json").string(), init = (dir_ / "init.json").string();
  const testing::CommandResult r =
      Run("probe " + args + " --params " + truth + " " + init + " --segment 3 -o " + (dir_ / "seg.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  const json j = json::parse(ReadText(dir_ / "seg.json"));
  EXPECT_EQ(j["probe"]["pixels"], 128);
  EXPECT_EQ(j["probe"]["spp"], 64);
  const json& points = j["points"];
  ASSERT_EQ(points.size(), 5u);
  EXPECT_EQ(points[0]["label"], truth);
  EXPECT_EQ(points[0]["segment_t"], 0.0);
  EXPECT_EQ(points[1]["segment_t"], 1.0);
  const FurParams<double> a = SeedTruth(), b = LoadFurParams(init);
  for (int k = 2; k < 5; ++k) {
    const double t = points[k]["segment_t"].get<double>();
    EXPECT_DOUBLE_EQ(t, (k - 1) / 4.0);
    ExpectParamsObject(points[k]["params"], "segment point");
    for (int i = 0; i < kNumFurParams; ++i) {
      EXPECT_NEAR(points[k]["params"][std::string(kFurParamNames[i])].get<double>(), a[i] + t * (b[i] - a[i]),
                  1e-12);
    }
  }
  for (const json& p : points) ASSERT_TRUE(p["loss"].is_number()) << p.dump();
  // The truth fits its own target better than the start (eta, kappa and
  // sigma_c_a off), by far more than the probe's noise here.
  EXPECT_LT(points[0]["loss"].get<double>(), 0.5 * points[1]["loss"].get<double>());
  // The same pixels and seeds at every point: a file's loss does not depend on
  // what else is measured, nor on the order.
  const testing::CommandResult again =
      Run("probe " + args + " --params " + init + " " + truth + " -o " + (dir_ / "two.json").string());
  ASSERT_EQ(again.status, 0) << again.err;
  const json two = json::parse(ReadText(dir_ / "two.json"));
  ASSERT_EQ(two["points"].size(), 2u);
  EXPECT_EQ(two["points"][0]["loss"], points[1]["loss"]);
  EXPECT_EQ(two["points"][1]["loss"], points[0]["loss"]);
  EXPECT_TRUE(two["points"][0]["segment_t"].is_null());
}

TEST_F(ProbeCommand, ASegmentNeedsTwoFilesAndNothingIsWritten) {
  const std::string out = (dir_ / "p.json").string();
  const testing::CommandResult r =
      Run("probe " + ExperimentArgs() + " --params " + (dir_ / "truth.json").string() + " --segment 2 -o " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--segment needs exactly two --params files (1 given)"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace hairceres
