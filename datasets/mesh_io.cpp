// Mesh files. assimp is confined to this file.
#include "datasets/mesh_io.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>
#include <unordered_map>

#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong::datasets {
namespace {

template <class T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

uint8_t to_byte(float c) { return static_cast<uint8_t>(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f)); }

std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

// ---- PLY reading ----

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> props;
};

PlyType ply_type(const std::string& t, const std::string& file) {
  static const std::map<std::string, PlyType> types = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  auto it = types.find(t);
  if (it == types.end()) throw InputError(file + ": PLY header: unknown property type '" + t + "'");
  return it->second;
}

size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 4;
}

class PlyValues {
 public:
  PlyValues(const std::string& data, size_t pos, int format, std::string file)
      : data_(data), pos_(pos), format_(format), file_(std::move(file)) {
    if (format_ == 0) text_.str(data_.substr(pos_));
  }
  double read(PlyType t) {
    if (format_ == 0) {
      double v;
      if (!(text_ >> v)) throw InputError(file_ + ": PLY body: truncated or malformed ascii data");
      return v;
    }
    const size_t n = type_size(t);
    if (pos_ + n > data_.size()) throw InputError(file_ + ": PLY body: truncated (file ends early)");
    char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    const bool swap = (format_ == 1) != (std::endian::native == std::endian::little);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case PlyType::kInt8: return static_cast<int8_t>(b[0]);
      case PlyType::kUint8: return static_cast<uint8_t>(b[0]);
      case PlyType::kInt16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::kUint16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::kInt32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::kUint32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, b, 4); return v; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }

 private:
  const std::string& data_;
  size_t pos_;
  int format_;  // 0 ascii, 1 binary little endian, 2 binary big endian
  std::string file_;
  std::istringstream text_;
};

TriangleMesh read_ply(const fs::path& path) {
  const std::string file = path.string();
  const std::string data = read_file(path);
  const size_t end = data.find("end_header");
  if (data.compare(0, 3, "ply") != 0 || end == std::string::npos)
    throw InputError(file + ": not a PLY file (no 'ply' magic or no 'end_header')");
  size_t body = data.find('\n', end);
  if (body == std::string::npos) throw InputError(file + ": PLY header not terminated by a newline");
  ++body;
  std::istringstream header(data.substr(0, end));
  std::string line;
  int format = -1;
  std::vector<PlyElement> elements;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string f;
      ls >> f;
      format = f == "ascii" ? 0 : f == "binary_little_endian" ? 1 : f == "binary_big_endian" ? 2 : -1;
      if (format < 0) throw InputError(file + ": PLY header: unknown format '" + f + "'");
    } else if (word == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw InputError(file + ": PLY header: malformed line '" + line + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw InputError(file + ": PLY header: property before any element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        p.count_type = ply_type(ct, file);
        p.type = ply_type(it, file);
      } else {
        p.type = ply_type(t, file);
        ls >> p.name;
      }
      elements.back().props.push_back(p);
    }
  }
  if (format < 0) throw InputError(file + ": PLY header: no format line");
  PlyValues in(data, body, format, file);
  TriangleMesh m;
  std::vector<std::array<int, 3>> faces;
  bool has_vertex = false;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1, ifl = -1;
    std::vector<int> scalar_props;
    for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
      const std::string& n = e.props[k].name;
      if (is_vertex && !e.props[k].is_list) {
        if (n == "x") ix = k;
        else if (n == "y") iy = k;
        else if (n == "z") iz = k;
        else if (n == "red" || n == "r" || n == "diffuse_red") ir = k;
        else if (n == "green" || n == "g" || n == "diffuse_green") ig = k;
        else if (n == "blue" || n == "b" || n == "diffuse_blue") ib = k;
        else if (n != "nx" && n != "ny" && n != "nz" && n != "alpha" && n != "s" && n != "t" && n != "u" &&
                 n != "v" && n != "texture_u" && n != "texture_v")
          scalar_props.push_back(k);
      }
      if (is_face && e.props[k].is_list && (n == "vertex_indices" || n == "vertex_index")) ifl = k;
    }
    if (is_vertex) {
      if (ix < 0 || iy < 0 || iz < 0) throw InputError(file + ": PLY vertex element lacks x, y or z");
      has_vertex = true;
      m.vertices.resize(e.count, 3);
      const bool colors = ir >= 0 && ig >= 0 && ib >= 0;
      if (colors) m.colors.resize(e.count, 3);
      for (int k : scalar_props) m.vertex_scalars[e.props[k].name].resize(e.count);
      std::vector<double> vals(e.props.size());
      for (int64_t i = 0; i < e.count; ++i) {
        for (size_t k = 0; k < e.props.size(); ++k) {
          if (e.props[k].is_list) {
            const int64_t n = static_cast<int64_t>(in.read(e.props[k].count_type));
            for (int64_t j = 0; j < n; ++j) in.read(e.props[k].type);
            vals[k] = 0;
          } else {
            vals[k] = in.read(e.props[k].type);
          }
        }
        m.vertices.row(i) << vals[ix], vals[iy], vals[iz];
        if (colors) {
          const bool bytes = e.props[ir].type != PlyType::kFloat32 && e.props[ir].type != PlyType::kFloat64;
          const double s = bytes ? 1.0 / 255.0 : 1.0;
          m.colors.row(i) << static_cast<float>(std::clamp(vals[ir] * s, 0.0, 1.0)),
              static_cast<float>(std::clamp(vals[ig] * s, 0.0, 1.0)), static_cast<float>(std::clamp(vals[ib] * s, 0.0, 1.0));
        }
        for (int k : scalar_props) m.vertex_scalars[e.props[k].name][i] = static_cast<float>(vals[k]);
      }
      if (!m.vertices.allFinite()) throw InputError(file + ": PLY vertices contain NaN or infinite coordinates");
    } else {
      for (int64_t i = 0; i < e.count; ++i) {
        for (size_t k = 0; k < e.props.size(); ++k) {
          if (!e.props[k].is_list) {
            in.read(e.props[k].type);
            continue;
          }
          const int64_t n = static_cast<int64_t>(in.read(e.props[k].count_type));
          if (n < 0 || n > 1000000) throw InputError(file + ": PLY face " + std::to_string(i) + ": bad vertex count");
          std::vector<int> idx(n);
          for (int64_t j = 0; j < n; ++j) idx[j] = static_cast<int>(in.read(e.props[k].type));
          if (is_face && static_cast<int>(k) == ifl)
            for (int64_t j = 1; j + 1 < n; ++j) faces.push_back({idx[0], idx[j], idx[j + 1]});
        }
      }
    }
  }
  if (!has_vertex) throw InputError(file + ": PLY file has no vertex element");
  if (faces.empty()) throw InputError(file + ": PLY file holds no faces (a point cloud is not a mesh)");
  m.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces[f][k] < 0 || faces[f][k] >= m.num_vertices())
        throw InputError(file + ": PLY face " + std::to_string(f) + ": vertex index " + std::to_string(faces[f][k]) +
                         " out of range (" + std::to_string(m.num_vertices()) + " vertices)");
      m.faces(static_cast<Eigen::Index>(f), k) = faces[f][k];
    }
  }
  return m;
}

// Merges vertices with bit-identical positions (keeps the first one's colour).
void weld_identical_positions(TriangleMesh& m) {
  struct Hash {
    size_t operator()(const std::array<double, 3>& p) const {
      size_t h = 1469598103934665603ull;
      for (double d : p) {
        uint64_t b;
        std::memcpy(&b, &d, 8);
        h = (h ^ b) * 1099511628211ull;
      }
      return h;
    }
  };
  std::unordered_map<std::array<double, 3>, int, Hash> index;
  std::vector<int> remap(m.num_vertices());
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    const std::array<double, 3> p{m.vertices(i, 0) + 0.0, m.vertices(i, 1) + 0.0, m.vertices(i, 2) + 0.0};
    auto [it, inserted] = index.try_emplace(p, static_cast<int>(keep.size()));
    if (inserted) keep.push_back(i);
    remap[i] = it->second;
  }
  if (keep.size() == static_cast<size_t>(m.num_vertices())) return;
  TriangleMesh w;
  w.vertices.resize(static_cast<Eigen::Index>(keep.size()), 3);
  if (m.has_colors()) w.colors.resize(w.vertices.rows(), 3);
  for (size_t j = 0; j < keep.size(); ++j) {
    w.vertices.row(j) = m.vertices.row(keep[j]);
    if (m.has_colors()) w.colors.row(j) = m.colors.row(keep[j]);
  }
  for (auto& [name, s] : m.vertex_scalars) {
    Eigen::VectorXf t(static_cast<Eigen::Index>(keep.size()));
    for (size_t j = 0; j < keep.size(); ++j) t[j] = s[keep[j]];
    w.vertex_scalars[name] = t;
  }
  w.faces = m.faces;
  for (Eigen::Index f = 0; f < w.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) w.faces(f, k) = remap[m.faces(f, k)];
  m = std::move(w);
}

TriangleMesh read_with_assimp(const fs::path& path) {
  const std::string file = path.string();
  Assimp::Importer importer;
  // Normals and texture coordinates would split vertices at creases and seams; only positions and
  // colours matter here.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                          aiComponent_TEXCOORDS | aiComponent_BONEWEIGHTS |
                                                          aiComponent_ANIMATIONS | aiComponent_CAMERAS |
                                                          aiComponent_LIGHTS);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      file, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_RemoveComponent | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode) throw InputError(file + ": cannot read mesh: " + importer.GetErrorString());
  TriangleMesh m;
  std::vector<Eigen::Vector3d> verts;
  std::vector<Eigen::Vector3f> cols;
  std::vector<std::array<int, 3>> faces;
  bool any_colors = false, all_colors = true;
  // Walk the node tree, applying each node's accumulated transform to its meshes.
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack{{scene->mRootNode, scene->mRootNode->mTransformation}};
  while (!stack.empty()) {
    auto [node, xf] = stack.back();
    stack.pop_back();
    for (unsigned c = 0; c < node->mNumChildren; ++c)
      stack.push_back({node->mChildren[c], xf * node->mChildren[c]->mTransformation});
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[k]];
      if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
      const int base = static_cast<int>(verts.size());
      const bool has_c = mesh->HasVertexColors(0);
      any_colors |= has_c;
      all_colors &= has_c;
      for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
        const aiVector3D p = xf * mesh->mVertices[i];
        verts.emplace_back(p.x, p.y, p.z);
        if (has_c) {
          const aiColor4D& c = mesh->mColors[0][i];
          cols.emplace_back(std::clamp(c.r, 0.f, 1.f), std::clamp(c.g, 0.f, 1.f), std::clamp(c.b, 0.f, 1.f));
        } else {
          cols.emplace_back(0.5f, 0.5f, 0.5f);
        }
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;
        faces.push_back({base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                         base + static_cast<int>(face.mIndices[2])});
      }
    }
  }
  if (faces.empty()) throw InputError(file + ": the file holds no triangles");
  m.vertices.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) m.vertices.row(i) = verts[i].transpose();
  if (!m.vertices.allFinite()) throw InputError(file + ": vertices contain NaN or infinite coordinates");
  if (any_colors && all_colors) {
    m.colors.resize(m.vertices.rows(), 3);
    for (size_t i = 0; i < cols.size(); ++i) m.colors.row(i) = cols[i].transpose();
  }
  m.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.faces.row(f) << faces[f][0], faces[f][1], faces[f][2];
  return m;
}

}  // namespace

std::string ply_bytes(const TriangleMesh& m) {
  const bool colors = m.has_colors();
  for (const auto& [name, s] : m.vertex_scalars)
    if (s.size() != m.num_vertices())
      throw InputError("write_ply: vertex scalar '" + name + "' has " + std::to_string(s.size()) + " values for " +
                       std::to_string(m.num_vertices()) + " vertices");
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment pong mesh, metres\n";
  h << "element vertex " << m.num_vertices() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (colors) h << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& [name, s] : m.vertex_scalars) h << "property float " << name << "\n";
  h << "element face " << m.num_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string out = h.str();
  out.reserve(out.size() + m.num_vertices() * (12 + 3 + 4 * m.vertex_scalars.size()) + m.num_faces() * 13);
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    for (int k = 0; k < 3; ++k) put(out, static_cast<float>(m.vertices(i, k)));
    if (colors)
      for (int k = 0; k < 3; ++k) put(out, to_byte(m.colors(i, k)));
    for (const auto& [name, s] : m.vertex_scalars) put(out, s[i]);
  }
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    put(out, static_cast<uint8_t>(3));
    for (int k = 0; k < 3; ++k) put(out, static_cast<int32_t>(m.faces(f, k)));
  }
  return out;
}

void write_ply(const TriangleMesh& mesh, const fs::path& path) { write_file_atomic(path, ply_bytes(mesh)); }

void write_obj(const TriangleMesh& m, const fs::path& path) {
  std::string out = "# pong mesh, metres\n";
  char buf[160];
  const bool colors = m.has_colors();
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    if (colors)
      std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g %.4g %.4g %.4g\n", m.vertices(i, 0), m.vertices(i, 1),
                    m.vertices(i, 2), m.colors(i, 0), m.colors(i, 1), m.colors(i, 2));
    else
      std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2));
    out += buf;
  }
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    std::snprintf(buf, sizeof buf, "f %d %d %d\n", m.faces(f, 0) + 1, m.faces(f, 1) + 1, m.faces(f, 2) + 1);
    out += buf;
  }
  write_file_atomic(path, out);
}

void write_stl(const TriangleMesh& m, const fs::path& path) {
  std::string out(80, ' ');
  std::memcpy(out.data(), "pong mesh, metres", 17);
  put(out, static_cast<uint32_t>(m.num_faces()));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)),
                          c = m.vertices.row(m.faces(f, 2));
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() > 0) n.normalize();
    for (const Eigen::Vector3d& v : {n, a, b, c})
      for (int k = 0; k < 3; ++k) put(out, static_cast<float>(v[k]));
    put(out, static_cast<uint16_t>(0));
  }
  write_file_atomic(path, out);
}

void write_mesh(const TriangleMesh& mesh, const fs::path& path) {
  const std::string e = lower_ext(path);
  if (e == ".ply") write_ply(mesh, path);
  else if (e == ".obj") write_obj(mesh, path);
  else if (e == ".stl") write_stl(mesh, path);
  else throw InputError(path.string() + ": cannot write meshes of type '" + e + "' (use .ply, .obj or .stl)");
}

TriangleMesh read_mesh(const fs::path& path, const ReadMeshOptions& options) {
  require_file(path, "mesh");
  TriangleMesh m = lower_ext(path) == ".ply" ? read_ply(path) : read_with_assimp(path);
  if (options.join_identical_vertices) weld_identical_positions(m);
  return m;
}

}  // namespace pong::datasets
