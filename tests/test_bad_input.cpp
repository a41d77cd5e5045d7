// Bad input at the command line: every case exits with status 2,
// prints one line on stderr naming the file or parameter at fault, prints
// nothing on stdout and leaves no output file behind. Usage errors print the
// usage instead of the single line.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cost/parameter_block.h"
#include "render/groom.h"
#include "render/image_io.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::Append;
using testing::CommandResult;
using testing::HandMadeHair;
using testing::HandMadeTfx;
using testing::Listing;
using testing::Poke;
using testing::TinyScene;

std::string Bytes(const std::vector<unsigned char>& b) { return std::string(b.begin(), b.end()); }

class BadInput : public testing::TinySceneCliTest {
 protected:

  std::string Out(const std::string& name) const { return (dir_ / "out" / name).string(); }
  std::string Scene(const json& doc, const std::string& name = "in/s.json") {
    return Write(name, doc.dump());
  }
  std::string Render(const std::string& scene, const std::string& extra = "") {
    return "render --scene " + scene + " --params " + truth_ + " --spp 1 -o " + Out("img.exr") + " " +
           extra;
  }
  // An estimate that would take about a second, writing into out/est.
  std::string Estimate(const std::string& extra, const std::string& out = "") {
    return "--out " + (out.empty() ? Out("est") : out) + " --lm-outer 1 --lm-pixels 8 --lm-spp 2 --target-spp 4 --eval-spp 4 " +
           extra;
  }

  // Exit 2, exactly one line on stderr that holds every fragment, nothing
  // on stdout, nothing in out/.
  void ExpectBadInput(const CommandResult& r, const std::vector<std::string>& fragments) {
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("hairceres: ", 0), 0u) << r.err;
    for (const std::string& f : fragments) EXPECT_NE(r.err.find(f), std::string::npos) << f << " in " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(Listing(dir_ / "out"), std::vector<std::string>{}) << r.err;
  }
  // A usage error: exit 2, the fragments, and the usage.
  void ExpectUsageError(const CommandResult& r, const std::vector<std::string>& fragments) {
    EXPECT_EQ(r.status, 2) << r.err;
    for (const std::string& f : fragments) EXPECT_NE(r.err.find(f), std::string::npos) << f << " in " << r.err;
    EXPECT_NE(r.err.find("Usage:"), std::string::npos) << r.err;
    EXPECT_EQ(Listing(dir_ / "out"), std::vector<std::string>{});
  }

  // An existing folder in which no file can be created, or "" if this
  // machine offers none (root ignores permissions; sysfs refuses new files).
  std::string UnwritableFolder() {
    fs::path folder;
    if (::geteuid() != 0) {
      folder = dir_ / "locked";
      fs::create_directories(folder);
      fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec);
    } else {
      folder = "/sys/kernel";
    }
    const fs::path probe = folder / "hairceres_probe";
    if (!fs::is_directory(folder) || std::ofstream(probe)) {
      std::error_code ec;
      fs::remove(probe, ec);
      return {};
    }
    return folder.string();
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_ / "locked", fs::perms::owner_all, ec);
    CliTest::TearDown();
  }
};

TEST_F(BadInput, MissingOrUnreadableInputFiles) {
  const std::string missing = (dir_ / "in" / "nope.json").string();
  const std::string folder = (dir_ / "in").string();
  ExpectBadInput(Run("render --scene " + scene_ + " --params " + missing + " -o " + Out("img.exr")),
                 {missing, "cannot open parameter file"});
  ExpectBadInput(Run("render --scene " + scene_ + " --params " + folder + " -o " + Out("img.exr")),
                 {folder, "is a folder"});
  ExpectBadInput(Run(Render(missing)), {missing, "cannot open scene file"});
  ExpectBadInput(Run(Render(folder)), {folder, "is a folder"});
  json doc = TinyScene();
  doc["groom"] = json::parse(R"({"file": "absent.hair"})");
  ExpectBadInput(Run(Render(Scene(doc))), {(dir_ / "in" / "absent.hair").string(), "no such file"});
  ExpectBadInput(Run("bcsdf --batch " + missing), {missing, "cannot open batch file"});
  ExpectBadInput(Run("bcsdf --batch " + folder), {folder, "is a folder"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --init " + missing)), {missing, "cannot open"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --truth " + missing)), {missing, "cannot open"});
  const std::string no_image = (dir_ / "in" / "t.exr").string();
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --target " + no_image)), {no_image, "no such file"});
}

TEST_F(BadInput, MalformedScenesNameTheFileAndTheKey) {
  struct Case {
    std::string text, fragment;
  };
  json unknown = TinyScene();
  unknown["views"][0]["camera"]["zoom"] = 2;
  json wrong_type = TinyScene();
  wrong_type["views"][0]["camera"]["width"] = "eight";
  json fractional = TinyScene();
  fractional["views"][0]["camera"]["height"] = 4.5;
  json missing = TinyScene();
  missing.erase("groom");
  std::string duplicate = TinyScene().dump();
  duplicate.insert(1, "\"background\": 1, \"background\": 2, ");
  const std::vector<Case> cases = {
      {"{\"groom\": ", "invalid JSON"},
      {"[1, 2]", "must be a JSON object"},
      {unknown.dump(), "views[0].camera.zoom: unknown key"},
      {wrong_type.dump(), "views[0].camera.width: must be an integer"},
      {fractional.dump(), "views[0].camera.height: must be an integer"},
      {missing.dump(), "groom: required key is missing"},
      {duplicate, "background: duplicate key"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string path = Write("in/bad.json", c.text);
    ExpectBadInput(Run(Render(path)), {path + ": ", c.fragment});
  }
}

TEST_F(BadInput, ViewWithoutLight) {
  json empty = TinyScene();
  empty["views"][0]["lights"] = json::array();
  const std::string path = Scene(empty);
  ExpectBadInput(Run(Render(path)), {path, "views[0].lights: must hold at least one light"});
  json absent = TinyScene();
  absent["views"][0].erase("lights");
  ExpectBadInput(Run(Render(Scene(absent))), {path, "views[0].lights: required key is missing"});
  // The estimate reads scenes through the same parser.
  ExpectBadInput(Run(Estimate("--scene " + Scene(empty))), {path, "views[0].lights"});
}

// Each command reads parameter files through the same checks: one case of
// each kind per command, the full list is BcsdfTest's BadParameterFilesAreNamed.
TEST_F(BadInput, BadParameterFilesInEveryCommand) {
  json outside = FurParamsToJson(SeedTruth());
  outside["eta"] = 2.5;
  const std::string outside_path = Write("in/outside.json", outside.dump());
  json unknown = FurParamsToJson(SeedTruth());
  unknown["gamma"] = 1;
  const std::string unknown_path = Write("in/unknown.json", unknown.dump());
  json missing = FurParamsToJson(SeedTruth());
  missing.erase("g");
  const std::string missing_path = Write("in/missing.json", missing.dump());
  // JSON has no NaN or infinity: an overflowing literal is what a file can hold.
  const std::string infinite_path = Write("in/infinite.json", "{\"l\": 1e999}");
  const std::string trailing_path = Write("in/trailing.json", FurParamsToJson(SeedTruth()).dump() + " 7");

  ExpectBadInput(Run("render --scene " + scene_ + " --params " + outside_path + " -o " + Out("img.exr")),
                 {outside_path, "'eta' = 2.5 is outside its bounds"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --init " + unknown_path)),
                 {unknown_path, "unknown parameter 'gamma'"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --truth " + missing_path)),
                 {missing_path, "missing parameter 'g'"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --truth " + infinite_path)), {infinite_path, "1e999"});
  ExpectBadInput(Run("bcsdf --params " + trailing_path + " --theta-i 0 --theta-o 0 --phi 0 --h 0"),
                 {trailing_path, "malformed JSON"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --truth " + truth_ + " --fix kappa,gamma")),
                 {"--fix", "'gamma'"});
}

TEST_F(BadInput, HOutsideMinusOneToOne) {
  const std::string query = "bcsdf --params " + truth_ + " --theta-i 10 --theta-o -10 --phi 30 --h ";
  for (const char* h : {"1.5", "-1.0001", "1.0000001", "-7"}) {
    ExpectBadInput(Run(query + h), {"h = " + std::string(h).substr(0, 5), "is outside [-1, 1]"});
  }
  for (const char* h : {"nan", "inf", "-inf"}) ExpectBadInput(Run(query + h), {"h is not finite"});
  // The ends are inside.
  for (const char* h : {"1", "-1"}) EXPECT_EQ(Run(query + h).status, 0) << h;
  const json line = {{"params", FurParamsToJson(SeedTruth())}, {"theta_i", 0}, {"theta_o", 0}, {"phi", 0},
                     {"h", 2.0}};
  const std::string batch = Write("in/q.jsonl", line.dump() + "\n");
  ExpectBadInput(Run("bcsdf --batch " + batch), {batch + ":1: h = 2 is outside [-1, 1]"});
}

TEST_F(BadInput, CorruptGroomFilesNameTheGroomFile) {
  struct Case {
    std::string name;
    std::vector<unsigned char> bytes;
    std::string fragment;
  };
  std::vector<unsigned char> hair_counts = HandMadeHair();
  Poke<uint32_t>(&hair_counts, 8, 1000);  // points
  std::vector<unsigned char> hair_magic = HandMadeHair();
  hair_magic[0] = 'X';
  std::vector<unsigned char> hair_flags = HandMadeHair();
  Poke<uint32_t>(&hair_flags, 12, 0x80000002u);
  std::vector<unsigned char> hair_truncated = HandMadeHair();
  hair_truncated.resize(100);
  std::vector<unsigned char> tfx_counts = HandMadeTfx(3, 4);
  Poke<uint32_t>(&tfx_counts, 4, 1000);  // strands
  std::vector<unsigned char> tfx_version = HandMadeTfx(3, 4);
  Poke<float>(&tfx_version, 0, std::numeric_limits<float>::quiet_NaN());
  std::vector<unsigned char> tfx_offset = HandMadeTfx(3, 4);
  Poke<uint32_t>(&tfx_offset, 12, 16);  // positions inside the header
  const std::vector<Case> cases = {
      {"counts.hair", hair_counts, "exceed file size"},
      {"magic.hair", hair_magic, "bad magic"},
      {"flags.hair", hair_flags, "corrupt header"},
      {"truncated.hair", hair_truncated, "truncated"},
      {"counts.tfx", tfx_counts, "exceed file size"},
      {"version.tfx", tfx_version, "corrupt header"},
      {"offset.tfx", tfx_offset, "corrupt header"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string groom = Write("in/" + c.name, Bytes(c.bytes));
    json doc = TinyScene();
    doc["groom"] = {{"file", c.name}, {"radius", 0.01}};
    ExpectBadInput(Run(Render(Scene(doc))), {groom + ": ", c.fragment});
  }
  // The hand-made files themselves are fine.
  json doc = TinyScene();
  doc["groom"] = {{"file", "good.hair"}};
  Write("in/good.hair", Bytes(HandMadeHair()));
  EXPECT_EQ(Run(Render(Scene(doc))).status, 0);
}

TEST_F(BadInput, EmptyGrooms) {
  std::vector<unsigned char> no_strands = HandMadeHair();
  Poke<uint32_t>(&no_strands, 4, 0);
  // Two strands of one point each: nothing a fibre can be made of.
  std::vector<unsigned char> single_points;
  single_points.insert(single_points.end(), {'H', 'A', 'I', 'R'});
  Append<uint32_t>(&single_points, 2);     // strands
  Append<uint32_t>(&single_points, 2);     // points
  Append<uint32_t>(&single_points, 0x3);   // segments and points
  Append<uint32_t>(&single_points, 0);     // default segments
  Append<float>(&single_points, 0.01f);    // default thickness
  single_points.resize(128, 0);
  Append<uint16_t>(&single_points, 0);
  Append<uint16_t>(&single_points, 0);
  for (int i = 0; i < 6; ++i) Append<float>(&single_points, float(i));
  std::vector<unsigned char> tfx_no_strands = HandMadeTfx(3, 4);
  Poke<uint32_t>(&tfx_no_strands, 4, 0);
  struct Case {
    std::string name;
    std::vector<unsigned char> bytes;
    std::string fragment;
  };
  for (const Case& c : std::vector<Case>{{"none.hair", no_strands, "zero strands"},
                                         {"single.hair", single_points, "zero strands with two or more points"},
                                         {"none.tfx", tfx_no_strands, "zero strands"}}) {
    SCOPED_TRACE(c.name);
    const std::string groom = Write("in/" + c.name, Bytes(c.bytes));
    json doc = TinyScene();
    doc["groom"] = {{"file", c.name}};
    ExpectBadInput(Run(Render(Scene(doc))), {groom + ": ", c.fragment});
  }
  json procedural = TinyScene();
  procedural["groom"]["options"]["num_strands"] = 0;
  ExpectBadInput(Run(Render(Scene(procedural))), {"groom.options.num_strands: must be"});
  ExpectBadInput(Run(Estimate("--scene " + Scene(procedural))), {"groom.options.num_strands"});
}

TEST_F(BadInput, BadTargetImages) {
  Image good(8, 8, {"Y"});
  for (float& v : good.pixels) v = 0.5f;
  struct Case {
    std::string name;
    float value;
    std::string fragment;
  };
  for (const Case& c : std::vector<Case>{{"nan.exr", std::numeric_limits<float>::quiet_NaN(), "NaN"},
                                         {"inf.exr", std::numeric_limits<float>::infinity(), "infinite"},
                                         {"negative.exr", -0.25f, "negative"}}) {
    SCOPED_TRACE(c.name);
    Image bad = good;
    bad.at(5, 2) = c.value;
    const std::string path = (dir_ / "in" / c.name).string();
    WriteImage(path, bad);
    ExpectBadInput(Run(Estimate("--scene " + scene_ + " --target " + path)),
                   {path + ": pixel (5, 2)", c.fragment});
    EXPECT_FALSE(fs::exists(Out("est")));
  }
  const std::string text = Write("in/text.exr", "not an image at all\n");
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --target " + text)), {text, "not a readable image"});
  const std::string wide = (dir_ / "in" / "wide.exr").string();
  WriteImage(wide, Image(9, 8, {"Y"}));
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --target " + wide)), {wide, "is 9x8, expected 8x8"});
  // A target named in the scene file gets the same checks.
  json doc = TinyScene();
  doc["views"][0]["target"] = "wide.exr";
  ExpectBadInput(Run(Estimate("--scene " + Scene(doc))), {wide, "is 9x8, expected 8x8"});
  // --target is for single-view scenes.
  json two = TinyScene();
  two["views"].push_back(two["views"][0]);
  two["views"][1]["name"] = "b";
  const std::string good_path = (dir_ / "in" / "good.exr").string();
  WriteImage(good_path, good);
  ExpectBadInput(Run(Estimate("--scene " + Scene(two) + " --target " + good_path)),
                 {"--target", "2 views"});
  // A groom that no view sees leaves nothing to fit.
  json away = TinyScene();
  away["views"][0]["camera"]["look_at"] = {0, 0.5, 4};
  ExpectBadInput(Run(Estimate("--scene " + Scene(away) + " --target " + good_path)), {"covers no pixel"});
}

// A view's mask: wrong size, unreadable, all zero or leaving no fur pixel are
// one-line errors naming the scene file and the key.
TEST_F(BadInput, BadMasksNameTheirKey) {
  const auto with_mask = [&](const std::string& mask) {
    json doc = TinyScene();
    doc["views"][0]["mask"] = mask;
    return Scene(doc);
  };
  WriteImage((dir_ / "in" / "wide.png").string(), Image(9, 8, {"Y"}));
  Image zero(8, 8, {"Y"});
  WriteImage((dir_ / "in" / "zero.png").string(), zero);
  Write("in/text.png", "not an image\n");
  Image corner(8, 8, {"Y"});
  corner.at(0, 0) = 1.0f;  // the top-left corner: no fibre there
  WriteImage((dir_ / "in" / "corner.png").string(), corner);
  const std::string key = "views[0].mask";
  ExpectBadInput(Run(Estimate("--scene " + with_mask("wide.png") + " --truth " + truth_)), {key, "is 9x8, expected 8x8"});
  ExpectBadInput(Run(Estimate("--scene " + with_mask("zero.png") + " --truth " + truth_)), {key, "no nonzero pixel"});
  ExpectBadInput(Run(Estimate("--scene " + with_mask("text.png") + " --truth " + truth_)), {key, "text.png"});
  ExpectBadInput(Run(Estimate("--scene " + with_mask("missing.png") + " --truth " + truth_)), {key, "missing.png"});
  ExpectBadInput(Run(Estimate("--scene " + with_mask("corner.png") + " --truth " + truth_)), {"covers no pixel"});
  // The exposure's own keys.
  json doc = TinyScene();
  doc["views"][0]["exposure"] = "auto";
  ExpectBadInput(Run(Estimate("--scene " + Scene(doc) + " --truth " + truth_)), {"exposure", "\"fit\""});
  doc["views"][0]["exposure"] = 1.0;
  doc["views"][0]["exposure_group"] = "session";
  ExpectBadInput(Run(Estimate("--scene " + Scene(doc) + " --truth " + truth_)), {"exposure_group", "only with"});
}

// Lights so strong that every estimate overflows: a pixel whose estimate is
// not finite is reported with its coordinates, never written, averaged over
// or dropped silently.
TEST_F(BadInput, NonFinitePixelsAreReportedWithTheirCoordinates) {
  json doc = TinyScene();
  doc["views"][0]["lights"][0]["irradiance"] = 1e308;
  const std::string scene = Scene(doc, "in/overflow.json");
  // Progress lines come first; the error is the last line.
  const auto expect_failure = [&](const CommandResult& r, const std::vector<std::string>& fragments) {
    EXPECT_EQ(r.status, 2) << r.err;
    const std::string last = r.err.substr(r.err.rfind('\n', r.err.size() - 2) + 1);
    for (const std::string& f : fragments) EXPECT_NE(last.find(f), std::string::npos) << f << " in " << r.err;
    EXPECT_EQ(Listing(dir_ / "out"), std::vector<std::string>{}) << r.err;
  };
  expect_failure(Run(Render(scene)), {scene, "view 'a': pixel (", "non-finite estimate"});
  expect_failure(Run(Estimate("--scene " + scene + " --truth " + truth_)),
                 {scene, "target render", "pixel (", "at the truth"});

  // With a finite target the estimate runs, and says which pixels it left out.
  Image target(8, 8, {"Y"});
  for (float& v : target.pixels) v = 0.5f;
  const std::string target_path = (dir_ / "in" / "target.exr").string();
  WriteImage(target_path, target);
  const CommandResult r = Run(Estimate("--scene " + scene + " --target " + target_path));
  ASSERT_EQ(r.status, 0) << r.err;
  const json result = json::parse(testing::ReadText(Out("est") + "/result.json"));
  EXPECT_TRUE(result["image_rel_mse"].is_null());
  for (const json& v : result["params"]) EXPECT_TRUE(v.is_number()) << result.dump();
  const std::string notes = result["notes"].dump();
  EXPECT_NE(notes.find("outer iteration 0: view 'a' pixel ("), std::string::npos) << notes;
  EXPECT_NE(notes.find("left out of this subset"), std::string::npos) << notes;
  EXPECT_NE(notes.find("estimate render, view 'a': pixel ("), std::string::npos) << notes;
  EXPECT_FALSE(fs::exists(Out("est") + "/estimate.exr"));
  EXPECT_NE(r.err.find("left out of this subset"), std::string::npos) << r.err;
  // So does Adam.
  const CommandResult adam = Run("--solver adam --adam-steps 1 --adam-batch 4 --adam-spp 2 --adam-deriv-spp 2 "
                                 "--eval-spp 4 --scene " + scene + " --target " + target_path +
                                 " --out " + Out("adam"));
  ASSERT_EQ(adam.status, 0) << adam.err;
  const std::string adam_notes =
      json::parse(testing::ReadText(Out("adam") + "/result.json"))["notes"].dump();
  EXPECT_NE(adam_notes.find("step 0: view 'a' pixel ("), std::string::npos) << adam_notes;
  EXPECT_NE(adam_notes.find("left out of this step"), std::string::npos) << adam_notes;
}

TEST_F(BadInput, UnwritableOutputs) {
  const std::string missing_folder = Out("missing/img.exr");
  ExpectBadInput(Run("render --scene " + scene_ + " --params " + truth_ + " -o " + missing_folder),
                 {missing_folder, "does not exist"});
  const std::string under_file = truth_ + "/img.exr";
  ExpectBadInput(Run("render --scene " + scene_ + " --params " + truth_ + " -o " + under_file),
                 {under_file, "does not exist"});
  ExpectBadInput(Run("render --scene " + scene_ + " --params " + truth_ + " -o " + Out("img.jpg")),
                 {Out("img.jpg"), "must end in .exr or .png"});
  ExpectBadInput(Run(Render(scene_, "--derivatives " + Out("d.png"))), {Out("d.png"), "must be an .exr"});
  // The statistics' folder is checked before the image is rendered and written.
  ExpectBadInput(Run(Render(scene_, "--stats " + Out("missing/s.json"))), {Out("missing/s.json")});
  ExpectBadInput(Run(Render(scene_, "--stats " + Out(""))), {Out(""), "is a folder"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --truth " + truth_, under_file)),
                 {under_file, "cannot create the output folder"});
  ExpectBadInput(Run("bcsdf --params " + truth_ + " --theta-i 0 --theta-o 0 --plot " + Out("missing/l.png")),
                 {Out("missing/l.png"), "does not exist"});
  ExpectBadInput(Run("bcsdf --params " + truth_ + " --theta-i 0 --theta-o 0 --plot " + Out("l.svg")),
                 {Out("l.svg"), "must be a .png"});

  const std::string locked = UnwritableFolder();
  if (locked.empty()) GTEST_SKIP() << "no unwritable folder on this machine";
  ExpectBadInput(Run("render --scene " + scene_ + " --params " + truth_ + " -o " + locked + "/img.exr"),
                 {locked + "/img.exr", "cannot write in folder"});
  ExpectBadInput(Run(Render(scene_, "--stats " + locked + "/s.json")), {locked + "/s.json", "cannot write"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --truth " + truth_, locked)),
                 {locked, "cannot write in folder"});
  ExpectBadInput(Run(Estimate("--scene " + scene_ + " --truth " + truth_, locked + "/est")),
                 {locked + "/est", "cannot create the output folder"});
  ExpectBadInput(Run("bcsdf --params " + truth_ + " --theta-i 0 --theta-o 0 --plot " + locked + "/l.png"),
                 {locked + "/l.png", "cannot write in folder"});
}

TEST_F(BadInput, UnknownSolverOrSubcommandPrintsTheUsage) {
  ExpectUsageError(Run("--solver newton"), {"--solver", "newton"});
  ExpectUsageError(Run("frobnicate"), {"frobnicate"});
  ExpectUsageError(Run("render --params " + truth_ + " -o " + Out("img.exr")), {"--scene"});
  ExpectUsageError(Run("--lm-sampling stratified"), {"--lm-sampling", "stratified"});
  ExpectUsageError(Run("--lm-pixels 0"), {"--lm-pixels"});
  ExpectUsageError(Run("--lm-initial-radius 0"), {"--lm-initial-radius"});
  ExpectUsageError(Run("--lm-line-search maybe"), {"--lm-line-search", "maybe"});
  ExpectUsageError(Run("--threads many"), {"--threads"});
}

// Adam's flags were unprefixed (and LM's sampling): a former name fails with
// one line naming the new one, in every command that takes the estimator's
// flags, before any work.
TEST_F(BadInput, FormerFlagNamesNameTheirNewNames) {
  const std::vector<std::pair<std::string, std::string>> renamed = {
      {"--batch 16", "--adam-batch"}, {"--spp 64", "--adam-spp"}, {"--deriv-spp 8", "--adam-deriv-spp"},
      {"--lr 0.02", "--adam-lr"}, {"--lr-decay-steps 5", "--adam-lr-decay-steps"}, {"--sampling uniform", "--lm-sampling"}};
  for (const auto& [given, now] : renamed) {
    for (const std::string command : {"", "compare ", "sweep "}) {
      const CommandResult r = Run(command + given + " --out " + Out("est"));
      const std::string flag = given.substr(0, given.find(' '));
      EXPECT_EQ(r.status, 2) << command << given << ": " << r.err;
      EXPECT_NE(r.err.find(flag + " is now " + now), std::string::npos) << command << given << ": " << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
      EXPECT_FALSE(fs::exists(Out("est"))) << command << given;
    }
  }
  // Sweep's grid lists were renamed too; `render` keeps its own --spp.
  const CommandResult sweep = Run("sweep --batch 16,32 --out " + Out("est"));
  EXPECT_EQ(sweep.status, 2) << sweep.err;
  EXPECT_NE(sweep.err.find("--batch is now --adam-batch"), std::string::npos) << sweep.err;
  const CommandResult render = Run(Render(scene_));
  EXPECT_EQ(render.status, 0) << render.err;
}

// CLI11's ranges let NaN through; the options reject it and infinities.
TEST_F(BadInput, NonFiniteNumericOptions) {
  ExpectUsageError(Run("--adam-lr nan"), {"--adam-lr", "finite"});
  ExpectUsageError(Run("--time-budget inf"), {"--time-budget"});
  ExpectUsageError(Run("--time-budget nan"), {"--time-budget", "finite"});
  ExpectUsageError(Run(Render(scene_, "--exposure nan")), {"--exposure", "finite"});
  ExpectBadInput(Run("bcsdf --params " + truth_ + " --theta-i nan --theta-o 0 --phi 0 --h 0"),
                 {"theta_i is not finite"});
  EXPECT_FALSE(fs::exists(Out("img.exr")));
}

}  // namespace
}  // namespace hairceres
