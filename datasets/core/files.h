// File helpers: reading whole files with clear errors, and writing outputs atomically so that a
// failed run never leaves a half-written file or folder over an earlier result.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace pong {

namespace fs = std::filesystem;

// Reads a whole file; throws IoError naming the path when it is missing or unreadable.
std::string read_file(const fs::path& path);

// Writes `bytes` to `path` through a temporary file in the same folder, then renames it into place
// (atomic on POSIX). Parent folders are created. Throws IoError on failure; the target is untouched.
void write_file_atomic(const fs::path& path, std::string_view bytes);

// A temporary folder beside `target` that becomes `target` on commit(). If the object is destroyed
// without commit() (an exception unwound it), the temporary folder is deleted and any earlier
// `target` is left as it was. On commit() an existing `target` is replaced as a whole.
class StagingDir {
 public:
  explicit StagingDir(fs::path target);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  // Where to write while staging.
  const fs::path& path() const { return staging_; }
  const fs::path& target() const { return target_; }
  void commit();

 private:
  fs::path target_;
  fs::path staging_;
  bool committed_ = false;
};

// Throws IoError naming `path` unless it is an existing regular file.
void require_file(const fs::path& path, std::string_view what);

}  // namespace pong
