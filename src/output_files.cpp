// Output helpers shared by the commands.
#include <filesystem>
#include <fstream>

#include "commands.h"

namespace hairceres {

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(path + ": cannot write (folder missing or not writable)");
    out << contents;
    if (!out.flush()) {
      out.close();
      fs::remove(tmp);
      throw InputError(path + ": write failed");
    }
  }
  fs::rename(tmp, target);
}

}  // namespace hairceres
