// Writing results: checked before any work, and never half-written.
#pragma once

#include <string>

namespace hairceres {

// Throws InputError naming `path` unless a file can be written there (its
// folder exists and takes a new file): checked before any work, so that a bad
// output path fails at once and leaves nothing behind.
void CheckOutputPath(const std::string& path);

// Writes `contents` to `path` through a temporary file and a rename, so that a
// reader never sees a half-written file (render/atomic_file.h).
void WriteFileAtomically(const std::string& path, const std::string& contents);

// Creates `folder` if needed; throws InputError naming it when that fails.
// Returns whether it existed before.
bool CreateOutputFolder(const std::string& folder);

}  // namespace hairceres
