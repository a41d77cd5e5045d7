// Atomic result files: written under a hidden temporary name, renamed into
// place on commit, and nothing left behind otherwise.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "render/atomic_file.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using testing::Listing;
using testing::ReadText;

class AtomicFileTest : public testing::TempDirTest {};

TEST_F(AtomicFileTest, CommitReplacesTheFileAndLeavesNoTemporary) {
  const std::string path = (dir_ / "result.json").string();
  std::ofstream(path) << "old";
  {
    AtomicFile file(path);
    EXPECT_EQ(fs::path(file.temp_path()).parent_path(), dir_);
    EXPECT_NE(file.temp_path(), path);
    std::ofstream(file.temp_path()) << "new";
    EXPECT_EQ(ReadText(path), "old");  // readers see the old file until the rename
    EXPECT_FALSE(file.Commit());
  }
  EXPECT_EQ(ReadText(path), "new");
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"result.json"});
}

TEST_F(AtomicFileTest, UncommittedTemporaryIsRemoved) {
  const std::string path = (dir_ / "image.exr").string();
  {
    AtomicFile file(path);
    std::ofstream(file.temp_path()) << "half written";
  }
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{});
}

TEST_F(AtomicFileTest, FailedCommitRemovesTheTemporary) {
  // A non-empty folder cannot be replaced by a file.
  fs::create_directories(dir_ / "taken" / "inside");
  AtomicFile file((dir_ / "taken").string());
  std::ofstream(file.temp_path()) << "data";
  EXPECT_TRUE(file.Commit());
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"taken"});
}

TEST_F(AtomicFileTest, TemporaryNamesAreUnique) {
  const std::string path = (dir_ / "x.csv").string();
  const AtomicFile a(path), b(path);
  EXPECT_NE(a.temp_path(), b.temp_path());
}

TEST_F(AtomicFileTest, OutputFolderProblems) {
  EXPECT_EQ(OutputFolderProblem((dir_ / "ok.json").string()), "");
  EXPECT_EQ(OutputFolderProblem((dir_ / "nope" / "x.json").string()),
            "folder " + (dir_ / "nope").string() + " does not exist");
  EXPECT_EQ(OutputFolderProblem(dir_.string()), "is a folder");
  const std::string file = (dir_ / "file").string();
  std::ofstream(file) << "";
  EXPECT_NE(OutputFolderProblem(file + "/x.json").find("does not exist"), std::string::npos);
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"file"});  // the probe is gone
}

}  // namespace
}  // namespace hairceres
