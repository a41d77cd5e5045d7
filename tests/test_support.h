// Shared helpers of the test suite.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "cost/parameter_block.h"
#include "render/fur_params.h"
#include "render/medulla_profiles.h"
#include "render/rng.h"

namespace hairceres::testing {

// The project's generator (render/rng.h): fixed seeds, same stream everywhere.
using TestRng = Rng;

inline std::string TestCacheDir() {
  const char* env = std::getenv("HAIRCERES_CACHE_DIR");
  return env && *env ? std::string(env) : std::string(HAIRCERES_TEST_CACHE_DIR);
}

// The default experiment's medulla profiles, built once per process (and once
// per build folder, through the cache).
inline const MedullaProfiles& DefaultTestProfiles() {
  static const std::shared_ptr<const MedullaProfiles> profiles =
      MedullaProfiles::LoadOrBuild(MedullaSettings{}, DefaultMedullaRange(), TestCacheDir());
  return *profiles;
}

// Parameters drawn uniformly inside the bounds, `margin` (a fraction of each
// range) away from them.
inline FurParams<double> RandomParams(TestRng& rng, double margin = 0.0) {
  FurParams<double> p;
  for (int i = 0; i < kNumFurParams; ++i) {
    const ParamBounds& b = kFurParamBounds[i];
    p[i] = rng.Uniform(b.lower + margin * b.range(), b.upper - margin * b.range());
  }
  return p;
}

// A fixture with a fresh, private folder per test, removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::path(::testing::TempDir()) /
           (std::string("hairceres_") + info->test_suite_name() + "_" + info->name() + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path dir_;
};

// What a command printed and its exit status.
struct CommandResult {
  int status = -1;
  std::string out, err;
};

// Runs `hairceres <args>` (the CLI under test) through the shell, capturing
// stdout and stderr in files of `dir`.
inline CommandResult RunCli(const std::string& args, const std::filesystem::path& dir) {
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string cmd = std::string(HAIRCERES_CLI) + " " + args + " >" + out + " 2>" + err;
  CommandResult r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::stringstream o, e;
  o << std::ifstream(out).rdbuf();
  e << std::ifstream(err).rdbuf();
  r.out = o.str();
  r.err = e.str();
  return r;
}

// The message of the E that fn() throws, or a test failure if it throws none.
template <typename E, typename Fn>
std::string ErrorMessageOf(Fn fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception of the expected type";
  return {};
}

}  // namespace hairceres::testing
