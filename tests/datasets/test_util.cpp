#include "test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>

namespace pong::datasets::test {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pong_datasets_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TriangleMesh cube_mesh(double s) {
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.vertices.row(i) << s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1);
  m.faces.resize(12, 3);
  m.faces << 0, 2, 1, 1, 2, 3,   // z = 0 (normal -z)
      4, 5, 6, 5, 7, 6,          // z = s
      0, 1, 4, 1, 5, 4,          // y = 0
      2, 6, 3, 3, 6, 7,          // y = s
      0, 4, 2, 2, 4, 6,          // x = 0
      1, 3, 5, 3, 7, 5;          // x = s
  return m;
}

TriangleMesh open_box_mesh(double s) {
  TriangleMesh c = cube_mesh(s);
  TriangleMesh m;
  m.vertices = c.vertices;
  m.faces.resize(10, 3);
  m.faces << c.faces.topRows(2), c.faces.bottomRows(8);
  return m;
}

TriangleMesh flipped_cube_mesh(double s) {
  TriangleMesh m = cube_mesh(s);
  m.faces.col(1).swap(m.faces.col(2));
  return m;
}

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

int run(const std::string& command, std::string* out) {
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0)
    if (out) out->append(buf.data(), n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace pong::datasets::test
