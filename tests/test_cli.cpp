// The hairceres command line: `bcsdf` output, batch mode, plots, and bad input
// (exit status 2 with one line naming the file and the parameter).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cost/parameter_block.h"
#include "render/bcsdf.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;

class CliTest : public testing::CliTest {
 protected:
  std::string SeedParamsFile(const std::string& name = "p.json") {
    return Write(name, FurParamsToJson(SeedTruth()).dump());
  }
};

TEST_F(CliTest, BcsdfPrintsValueLobesAndGradient) {
  const std::string params = SeedParamsFile();
  const CommandResult r =
      Run("bcsdf --params " + params + " --theta-i 20 --theta-o -20 --phi 150 --h 0.3");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("value") && j.contains("lobes") && j.contains("gradient"));
  EXPECT_EQ(j["lobes"].size(), 5u);
  EXPECT_EQ(j["gradient"].size(), 10u);
  // The same evaluation in process.
  using Jet10 = ceres::Jet<double, kNumFurParams>;
  FurParams<Jet10> pj;
  for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(SeedTruth()[i], i);
  const BcsdfConfig config{&testing::DefaultTestProfiles(), kAllLobes};
  const auto v = EvaluateBcsdf(pj, {20 * kDegToRad, -20 * kDegToRad, 150 * kDegToRad, 0.3}, config);
  EXPECT_NEAR(j["value"].get<double>(), v.total.a, 1e-12 * v.total.a);
  double lobe_sum = 0.0;
  for (auto name : kLobeNames) lobe_sum += j["lobes"][std::string(name)].get<double>();
  EXPECT_NEAR(lobe_sum, v.total.a, 1e-12 * v.total.a);
  for (int i = 0; i < kNumFurParams; ++i) {
    EXPECT_NEAR(j["gradient"][std::string(kFurParamNames[i])].get<double>(), v.total.v[i],
                1e-12 * std::abs(v.total.v[i]) + 1e-300);
  }
}

TEST_F(CliTest, BatchPrintsOneResultPerLineInOrder) {
  const nlohmann::json p = FurParamsToJson(SeedTruth());
  std::string lines;
  for (double h : {-0.5, 0.0, 0.7}) {
    lines += nlohmann::json{{"params", p}, {"theta_i", 10}, {"theta_o", -12}, {"phi", 30}, {"h", h}}
                 .dump() +
             "\n";
  }
  const CommandResult r = Run("bcsdf --batch " + Write("q.jsonl", lines));
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream out(r.out);
  std::string line;
  std::vector<double> values;
  while (std::getline(out, line)) values.push_back(nlohmann::json::parse(line)["value"].get<double>());
  ASSERT_EQ(values.size(), 3u);
  const BcsdfConfig config{&testing::DefaultTestProfiles(), kAllLobes};
  int k = 0;
  for (double h : {-0.5, 0.0, 0.7}) {
    const double v =
        EvaluateBcsdf(SeedTruth(), {10 * kDegToRad, -12 * kDegToRad, 30 * kDegToRad, h}, config)
            .total;
    EXPECT_NEAR(values[k++], v, 1e-12 * v);
  }
}

TEST_F(CliTest, PlotWritesAPng) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "no gnuplot";
  const std::string png = (dir_ / "lobes.png").string();
  const CommandResult r = Run("bcsdf --params " + SeedParamsFile() + " --theta-i 20 --theta-o -20 --plot " + png);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 1000u);
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

// Each bad parameter file: exit 2, one line naming the file and the parameter.
TEST_F(CliTest, BadParameterFilesAreNamed) {
  nlohmann::json p = FurParamsToJson(SeedTruth());
  struct Case {
    std::string name, text, expect;
  };
  nlohmann::json unknown = p;
  unknown["gamma"] = 1.0;
  nlohmann::json missing = p;
  missing.erase("kappa");
  nlohmann::json outside = p;
  outside["eta"] = 2.5;
  nlohmann::json kappa_zero = p;
  kappa_zero["kappa"] = 5e-5;  // 0 is allowed (no medulla), (0, 1e-4) is not
  nlohmann::json not_number = p;
  not_number["l"] = "two";
  std::string infinite = p.dump();
  infinite.replace(infinite.find("\"alpha\":") + 8, 3, "1e999");
  const std::vector<Case> cases = {
      {"unknown.json", unknown.dump(), "'gamma'"},
      {"missing.json", missing.dump(), "'kappa'"},
      {"outside.json", outside.dump(), "'eta'"},
      {"kappa0.json", kappa_zero.dump(), "'kappa'"},
      {"string.json", not_number.dump(), "'l'"},
      // JSON has no infinity: the overflowing literal is what the parser names.
      {"infinite.json", infinite, "1e999"},
      {"malformed.json", "{\"alpha\": 1,", "malformed"},
  };
  for (const Case& c : cases) {
    const std::string path = Write(c.name, c.text);
    const CommandResult r =
        Run("bcsdf --params " + path + " --theta-i 0 --theta-o 0 --phi 0 --h 0");
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(path), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.name;
  }
  const CommandResult missing_file =
      Run("bcsdf --params " + (dir_ / "nope.json").string() + " --theta-i 0 --theta-o 0 --phi 0 --h 0");
  EXPECT_EQ(missing_file.status, 2);
  EXPECT_NE(missing_file.err.find("nope.json"), std::string::npos);
}

TEST_F(CliTest, BadAnglesAndUsage) {
  const std::string params = SeedParamsFile();
  CommandResult r = Run("bcsdf --params " + params + " --theta-i 0 --theta-o 0 --phi 0 --h 1.5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("h"), std::string::npos);
  r = Run("bcsdf --params " + params + " --theta-i 95 --theta-o 0 --phi 0 --h 0");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("theta_i"), std::string::npos);
  r = Run("bcsdf --params " + params + " --theta-i 0");
  EXPECT_EQ(r.status, 2);
  r = Run("frobnicate");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("Usage"), std::string::npos);
  r = Run("--solver newton");
  EXPECT_EQ(r.status, 2);
  // A bad line of a batch names the file and the line.
  const std::string batch = Write("bad.jsonl", "{\"params\": {}, \"theta_i\": 0}\n");
  r = Run("bcsdf --batch " + batch);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(batch + ":1"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace hairceres
