// Error kinds shared by every stage. Each is caught at the executable boundary (tools/pong_main.cpp)
// and printed as one line, with a distinct non-zero exit code per kind.
//
// Messages name what is at fault: the file, then the field or frame, then what is wrong, e.g.
//   "runs/a/capture/transforms.json: frames[3].transform_matrix: not a rigid transform (det = 0.2)"
#pragma once

#include <stdexcept>
#include <string>

namespace pong {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  virtual int exit_code() const { return 1; }
};

// The user's input is wrong: a file's content, a field, a frame, an option value.
class InputError : public Error {
 public:
  using Error::Error;
  int exit_code() const override { return 2; }
};

// A file could not be read or written (missing, permissions, disk full).
class IoError : public Error {
 public:
  using Error::Error;
  int exit_code() const override { return 3; }
};

// A computation could not produce a valid result (degenerate geometry, solver failure, NaN).
class NumericalError : public Error {
 public:
  using Error::Error;
  int exit_code() const override { return 4; }
};

// The requested work does not fit the machine (memory, size limits).
class ResourceError : public Error {
 public:
  using Error::Error;
  int exit_code() const override { return 5; }
};

}  // namespace pong
