#include "render/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>

namespace hairceres {
namespace {

namespace fs = std::filesystem;

std::string TemporaryName(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  const std::string name = "." + p.filename().string() + ".tmp" + std::to_string(::getpid()) + "_" +
                           std::to_string(counter.fetch_add(1));
  return (p.parent_path() / name).string();
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), temp_path_(TemporaryName(path_)) {}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove(temp_path_, ignored);
}

std::error_code AtomicFile::Commit() {
  std::error_code ec;
  fs::rename(temp_path_, path_, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp_path_, ignored);
  }
  committed_ = !ec;
  return ec;
}

std::string OutputFolderProblem(const std::string& path) {
  fs::path folder = fs::path(path).parent_path();
  if (folder.empty()) folder = ".";
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return "folder " + folder.string() + " does not exist";
  if (fs::is_directory(path, ec)) return "is a folder";
  const AtomicFile probe(path);
  if (!std::ofstream(probe.temp_path())) return "cannot write in folder " + folder.string();
  return {};
}

}  // namespace hairceres
