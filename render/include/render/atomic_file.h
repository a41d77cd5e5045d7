// Result files are written under a temporary name in their destination's
// folder and renamed into place: a reader never sees a partial file, and a
// failed write leaves nothing behind.
#pragma once

#include <string>
#include <system_error>

namespace hairceres {

class AtomicFile {
 public:
  // Nothing is created yet: write the contents to temp_path(), then Commit().
  explicit AtomicFile(std::string path);
  // Removes the temporary file unless it was committed.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& path() const { return path_; }
  // Hidden, unique per process and call, never the final name; same folder
  // as path(), so that the rename is atomic.
  const std::string& temp_path() const { return temp_path_; }

  // Renames temp_path() over path(). On failure the temporary file is
  // removed and the error returned.
  std::error_code Commit();

 private:
  std::string path_, temp_path_;
  bool committed_ = false;
};

// The empty string if a file can be created in `path`'s folder (tried with a
// temporary file, removed again) and `path` is not a folder, else the problem:
// "folder F does not exist", "is a folder" or "cannot write in folder F".
std::string OutputFolderProblem(const std::string& path);

}  // namespace hairceres
