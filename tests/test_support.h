// Shared helpers of the test suite.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cost/parameter_block.h"
#include "render/fur_params.h"
#include "render/medulla_profiles.h"
#include "render/rng.h"

namespace hairceres::testing {

// The scene file tests/scenes/tiny.json.
inline const std::string kTinyScene = std::string(HAIRCERES_SOURCE_DIR) + "/tests/scenes/tiny.json";
// The CLI's exit status when interrupted (128 + SIGINT).
inline constexpr int kInterrupted = 130;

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

// An 8x8 view of a small swatch: a second or so per estimate.
inline nlohmann::json TinyScene() {
  return nlohmann::json::parse(R"({
    "groom": {"procedural": "swatch",
              "options": {"num_strands": 16, "points_per_strand": 4, "radius": 0.02}},
    "views": [{"name": "a",
               "camera": {"position": [0, 0.5, 2], "look_at": [0, 0.5, 0], "fov_deg": 40,
                          "width": 8, "height": 8},
               "lights": [{"type": "directional", "direction": [0.3, 0.5, 1], "irradiance": 3},
                          {"type": "environment", "radiance": 0.2}]}],
    "effects": {"max_depth": 2}})");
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

// Little-endian binary building blocks for hand-made groom files.
template <typename T>
inline void Append(std::vector<unsigned char>* bytes, const T& value) {
  const auto* p = reinterpret_cast<const unsigned char*>(&value);
  bytes->insert(bytes->end(), p, p + sizeof(T));
}
template <typename T>
inline void Poke(std::vector<unsigned char>* bytes, size_t offset, const T& value) {
  ASSERT_LE(offset + sizeof(T), bytes->size());
  std::memcpy(bytes->data() + offset, &value, sizeof(T));
}

// A small .hair file built by hand (independently of SaveHair): 2 strands of
// 3 and 2 points, with every optional array (segments, thickness,
// transparency, colour).
inline std::vector<unsigned char> HandMadeHair() {
  std::vector<unsigned char> b;
  b.insert(b.end(), {'H', 'A', 'I', 'R'});
  Append<uint32_t>(&b, 2);                      // strands
  Append<uint32_t>(&b, 5);                      // points
  Append<uint32_t>(&b, 0x1f);                   // all arrays
  Append<uint32_t>(&b, 2);                      // default segments
  Append<float>(&b, 0.5f);                      // default thickness
  Append<float>(&b, 0.0f);                      // default transparency
  for (int i = 0; i < 3; ++i) Append<float>(&b, 1.0f);
  b.resize(128, 0);
  Append<uint16_t>(&b, 2);
  Append<uint16_t>(&b, 1);
  for (int i = 0; i < 5; ++i) {
    Append<float>(&b, float(i));
    Append<float>(&b, float(2 * i));
    Append<float>(&b, float(-i));
  }
  for (int i = 0; i < 5; ++i) Append<float>(&b, 0.1f * float(i + 1));  // thickness
  for (int i = 0; i < 5; ++i) Append<float>(&b, 0.25f);                // transparency
  for (int i = 0; i < 15; ++i) Append<float>(&b, 0.5f);                // colour
  return b;
}

// A small valid .tfx: `strands` strands of `verts` points.
inline std::vector<unsigned char> HandMadeTfx(uint32_t strands, uint32_t verts) {
  std::vector<unsigned char> b;
  Append<float>(&b, 4.0f);
  Append<uint32_t>(&b, strands);
  Append<uint32_t>(&b, verts);
  Append<uint32_t>(&b, 160);
  b.resize(160, 0);
  for (uint32_t s = 0; s < strands; ++s) {
    for (uint32_t v = 0; v < verts; ++v) {
      Append<float>(&b, float(s));
      Append<float>(&b, float(v));
      Append<float>(&b, 0.5f);
      Append<float>(&b, v == 0 ? 0.0f : 1.0f);
    }
  }
  return b;
}

inline std::string ReadText(const std::filesystem::path& path) {
  std::stringstream text;
  text << std::ifstream(path, std::ios::binary).rdbuf();
  return text.str();
}

// The names in `dir` (hidden and temporary files included), sorted; empty if
// `dir` does not exist.
inline std::vector<std::string> Listing(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// What a command printed and its exit status.
struct CommandResult {
  int status = -1;
  std::string out, err;
};

// Runs `hairceres <args>` (the CLI under test) through the shell, capturing
// stdout and stderr in files of `dir`.
// ctest runs the unit tier with HAIRCERES_TEST_NO_CLI set (tests/CMakeLists.txt):
// a test there that runs the CLI fails, naming where its suite belongs.
inline void ExpectNotInTheUnitTier() {
  if (std::getenv("HAIRCERES_TEST_NO_CLI")) {
    ADD_FAILURE() << "a unit-tier test runs the CLI: add its suite to E2E_SUITES in tests/CMakeLists.txt";
  }
}

inline CommandResult RunCli(const std::string& args, const std::filesystem::path& dir) {
  ExpectNotInTheUnitTier();
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string cmd = std::string(HAIRCERES_CLI) + " " + args + " >" + out + " 2>" + err;
  CommandResult r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

// Runs the hairceres CLI (HAIRCERES_CLI) in a private folder.
class CliTest : public TempDirTest {
 protected:
  // Writes `text` to dir_/name (creating folders) and returns the path.
  std::string Write(const std::string& name, const std::string& text) {
    const std::filesystem::path p = dir_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }

  // `args` through the shell, as a user would type them.
  CommandResult Run(const std::string& args) {
    CommandResult r = RunCli(args, dir_);
    std::filesystem::remove(dir_ / "stdout");
    std::filesystem::remove(dir_ / "stderr");
    return r;
  }

  // Starts the CLI with `args` (no shell), stdout and stderr to files in dir_,
  // with this process's environment but for `env` ("NAME=value" each).
  pid_t Start(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
    ExpectNotInTheUnitTier();
    std::vector<std::string> argv_text = {HAIRCERES_CLI};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::vector<std::string> env_text = env;
    for (char** e = environ; *e; ++e) {
      const std::string entry(*e);
      const std::string name = entry.substr(0, entry.find('=') + 1);
      if (std::none_of(env.begin(), env.end(), [&](const std::string& o) { return o.rfind(name, 0) == 0; })) {
        env_text.push_back(entry);
      }
    }
    std::vector<char*> envp;
    for (std::string& e : env_text) envp.push_back(e.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, (dir_ / "stdout").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, (dir_ / "stderr").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    EXPECT_EQ(rc, 0) << "cannot start " << argv[0];
    return rc == 0 ? pid : -1;
  }

  // Waits until the started process's stderr contains `text` (true), or it
  // exits or `limit` passes (false).
  bool WaitForStderr(pid_t pid, const std::string& text,
                     std::chrono::seconds limit = std::chrono::seconds(300)) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end) {
      if (ReadText(dir_ / "stderr").find(text) != std::string::npos) return true;
      if (::waitpid(pid, nullptr, WNOHANG) == pid) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  // Starts the CLI, waits for `marker` on its stderr, sends SIGINT (Ctrl-C)
  // and waits for the end.
  CommandResult InterruptAt(const std::vector<std::string>& args, const std::string& marker,
                            const std::vector<std::string>& env = {}) {
    const pid_t pid = Start(args, env);
    EXPECT_GT(pid, 0);
    EXPECT_TRUE(WaitForStderr(pid, marker)) << "never saw " << marker << " in " << ReadText(dir_ / "stderr");
    ::kill(pid, SIGINT);
    return Finish(pid);
  }

  // A signal sent at a moment of a run, and what came of it.
  struct SignalledRun {
    CommandResult result;
    bool saw_marker = false;
    double startup_seconds = 0.0;  // from the start to the first byte on stderr
    double exit_seconds = 0.0;     // from the signal to the exit
  };

  // Starts the CLI, waits for `marker` on its stderr and then `delay` seconds,
  // sends `signal` and waits for the end: at most `limit` seconds, after which
  // the process is killed (status -1).
  SignalledRun SignalAt(const std::vector<std::string>& args, const std::string& marker, double delay, int signal,
                        const std::vector<std::string>& env = {}, double limit = 60.0) {
    using Clock = std::chrono::steady_clock;
    const auto seconds_since = [](Clock::time_point t) {
      return std::chrono::duration<double>(Clock::now() - t).count();
    };
    SignalledRun run;
    const auto start = Clock::now();
    const pid_t pid = Start(args, env);
    if (pid <= 0) return run;
    int raw = 0;
    bool ended = false;
    // The start-up: the machine's speed at the moment, for the bound on the exit.
    std::error_code ec;
    while (!ended && std::filesystem::file_size(dir_ / "stderr", ec) == 0 && seconds_since(start) < limit) {
      ended = ::waitpid(pid, &raw, WNOHANG) == pid;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    run.startup_seconds = seconds_since(start);
    while (!ended && seconds_since(start) < limit) {
      if (ReadText(dir_ / "stderr").find(marker) != std::string::npos) {
        run.saw_marker = true;
        break;
      }
      ended = ::waitpid(pid, &raw, WNOHANG) == pid;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (run.saw_marker) std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    const auto signalled = Clock::now();
    if (!ended) ::kill(pid, signal);
    while (!ended && seconds_since(signalled) < limit) {
      ended = ::waitpid(pid, &raw, WNOHANG) == pid;
      if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    run.exit_seconds = seconds_since(signalled);
    if (!ended) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &raw, 0);
    }
    run.result.status = ended && WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    run.result.out = ReadText(dir_ / "stdout");
    run.result.err = ReadText(dir_ / "stderr");
    return run;
  }

  // Waits for the started process to end; its exit status (-1 if killed).
  CommandResult Finish(pid_t pid) {
    int raw = 0;
    CommandResult r;
    if (::waitpid(pid, &raw, 0) == pid && WIFEXITED(raw)) r.status = WEXITSTATUS(raw);
    r.out = ReadText(dir_ / "stdout");
    r.err = ReadText(dir_ / "stderr");
    return r;
  }
};

// No hidden temporary file (render/atomic_file.h) anywhere under `dir`.
inline void ExpectNoTemporaryFiles(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir, ec)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

// The estimate's result.json after an interruption: "interrupted": true,
// finite parameters inside their bounds, and no temporary file beside it.
inline nlohmann::json ExpectInterruptedResult(const std::filesystem::path& folder) {
  const nlohmann::json result = nlohmann::json::parse(ReadText(folder / "result.json"));
  EXPECT_TRUE(result["interrupted"].get<bool>());
  for (int i = 0; i < kNumFurParams; ++i) {
    const std::string name(kFurParamNames[i]);
    const double v = result["params"][name].get<double>();
    EXPECT_TRUE(std::isfinite(v)) << name;
    EXPECT_GE(v, kFurParamBounds[i].lower) << name;
    EXPECT_LE(v, kFurParamBounds[i].upper) << name;
  }
  ExpectNoTemporaryFiles(folder);
  return result;
}

// A CLI test on TinyScene(): in/tiny.json, in/truth.json (the seed truth) and
// an empty out/.
class TinySceneCliTest : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    truth_ = Write("in/truth.json", FurParamsToJson(SeedTruth()).dump());
    scene_ = Write("in/tiny.json", TinyScene().dump());
    std::filesystem::create_directories(dir_ / "out");
  }

  std::string truth_, scene_;
};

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
