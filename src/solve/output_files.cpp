#include "solve/output_files.h"

#include <filesystem>
#include <fstream>

#include "cost/parameter_block.h"
#include "render/atomic_file.h"
#include "render/groom.h"
#include "render/image_io.h"
#include "render/scene.h"
#include "solve/input_error.h"

namespace hairceres {

bool IsBadInput(const std::exception& e) {
  return dynamic_cast<const InputError*>(&e) || dynamic_cast<const ParamError*>(&e) ||
         dynamic_cast<const ImageError*>(&e) || dynamic_cast<const SceneError*>(&e) ||
         dynamic_cast<const GroomError*>(&e);
}

void CheckOutputPath(const std::string& path) {
  const std::string problem = OutputFolderProblem(path);
  if (!problem.empty()) throw InputError(path + ": " + problem);
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  CheckOutputPath(path);
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    if (!out) throw InputError(path + ": cannot write");
    out << contents;
    if (!out.flush()) throw InputError(path + ": write failed");
  }
  if (const std::error_code ec = file.Commit()) throw InputError(path + ": cannot write: " + ec.message());
}

bool CreateOutputFolder(const std::string& folder) {
  std::error_code ec;
  const bool existed = std::filesystem::exists(folder, ec);
  std::filesystem::create_directories(folder, ec);
  if (ec || !std::filesystem::is_directory(folder)) {
    throw InputError(folder + ": cannot create the output folder");
  }
  return existed;
}

}  // namespace hairceres
