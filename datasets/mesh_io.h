// Mesh files: binary PLY with colours and named vertex scalars (the project's own format), OBJ and
// STL for collision pieces, and reading of anything assimp reads (OBJ, PLY, STL, glTF/GLB, OFF, ...).
//
// Conventions: vertices in the file's own units (callers scale; see import.h); faces counter-clockwise
// seen from outside. Writers go through write_file_atomic: a failure leaves no partial file.
#pragma once

#include <filesystem>
#include <string>

#include "datasets/core/mesh.h"

namespace pong::datasets {

namespace fs = std::filesystem;

// Binary little-endian PLY: "vertex" with float x y z, uchar red green blue (if mesh.has_colors(),
// linear [0,1] scaled by 255 and rounded), then one float property per vertex_scalars entry (in name
// order); "face" with a uchar-counted int list vertex_indices.
void write_ply(const TriangleMesh& mesh, const fs::path& path);
std::string ply_bytes(const TriangleMesh& mesh);

// Wavefront OBJ (v / f, 1-based; colours as the common "v x y z r g b" extension when present).
void write_obj(const TriangleMesh& mesh, const fs::path& path);
// Binary STL (per-face normals from the vertex order).
void write_stl(const TriangleMesh& mesh, const fs::path& path);

// Writes by extension: .ply, .obj, .stl. Throws InputError for any other extension.
void write_mesh(const TriangleMesh& mesh, const fs::path& path);

struct ReadMeshOptions {
  // Merge vertices with identical position (and attributes) so that a triangle soup such as STL
  // becomes an indexed, connected mesh (assimp's JoinIdenticalVertices).
  bool join_identical_vertices = true;
};

// Reads a triangle mesh. PLY files are parsed directly (ascii and binary, any numeric property types;
// keeps colours and extra float vertex properties, and keeps vertex order exactly, so write_ply +
// read_mesh round-trips); every other format goes through assimp (aiProcess_Triangulate |
// aiProcess_JoinIdenticalVertices), all meshes of the scene merged with their node transforms
// applied. Colours come from the first vertex colour set when present (clamped to [0,1]).
// Throws IoError if the file is missing/unreadable, InputError naming the file if it is malformed or
// holds no triangles.
TriangleMesh read_mesh(const fs::path& path, const ReadMeshOptions& options = {});

}  // namespace pong::datasets
