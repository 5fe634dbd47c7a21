#include "datasets/core/files.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "datasets/core/error.h"

namespace pong {
namespace {

// A name unique enough for concurrent writers in one folder: pid + a random suffix.
std::string temp_suffix() {
  static thread_local std::mt19937_64 rng{std::random_device{}() ^ static_cast<uint64_t>(::getpid())};
  std::ostringstream s;
  s << ".tmp-" << ::getpid() << '-' << std::hex << (rng() & 0xffffffULL);
  return s.str();
}

}  // namespace

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!fs::exists(path)) throw IoError(path.string() + ": file not found");
    throw IoError(path.string() + ": cannot open for reading: " + std::strerror(errno));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(path.string() + ": read failed");
  return ss.str();
}

void write_file_atomic(const fs::path& path, std::string_view bytes) {
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw IoError(path.parent_path().string() + ": cannot create folder: " + ec.message());
  }
  const fs::path tmp = path.string() + temp_suffix();
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(tmp.string() + ": cannot open for writing: " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      throw IoError(path.string() + ": write failed (disk full?)");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(path.string() + ": cannot move the finished file into place: " + ec.message());
  }
}

StagingDir::StagingDir(fs::path target) : target_(std::move(target)) {
  if (target_.empty()) throw IoError("output folder: empty path");
  target_ = target_.lexically_normal();
  if (target_.filename().empty()) target_ = target_.parent_path();
  std::error_code ec;
  if (target_.has_parent_path()) {
    fs::create_directories(target_.parent_path(), ec);
    if (ec) throw IoError(target_.parent_path().string() + ": cannot create folder: " + ec.message());
  }
  staging_ = target_.string() + temp_suffix();
  fs::create_directories(staging_, ec);
  if (ec) throw IoError(staging_.string() + ": cannot create folder: " + ec.message());
}

StagingDir::~StagingDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagingDir::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_)) {
    if (!fs::is_directory(target_)) throw IoError(target_.string() + ": exists and is not a folder");
    old = target_.string() + temp_suffix() + ".old";
    fs::rename(target_, old, ec);
    if (ec) throw IoError(target_.string() + ": cannot replace the earlier output: " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, target_);
    throw IoError(target_.string() + ": cannot move the finished output into place: " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

void require_file(const fs::path& path, std::string_view what) {
  if (!fs::exists(path)) throw IoError(path.string() + ": " + std::string(what) + " not found");
  if (!fs::is_regular_file(path)) throw IoError(path.string() + ": " + std::string(what) + " is not a file");
}

}  // namespace pong
