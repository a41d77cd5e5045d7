// Output helpers shared by the commands.
#include <fstream>

#include "commands.h"
#include "render/atomic_file.h"

namespace hairceres {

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

}  // namespace hairceres
