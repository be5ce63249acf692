/// \file
/// Plain mesh containers (geometry and connectivity only; rest data lives in the Model).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "vbd/core/types.hpp"

namespace vbd {

/// Tetrahedral mesh. Tets are positively oriented: det[x1−x0, x2−x0, x3−x0] > 0.
struct TetMesh {
  std::vector<Vec3d> X;                   ///< #V rest positions
  std::vector<std::array<Index, 4>> tets;  ///< #T
};

/// Triangle mesh (cloth, collider surfaces, the boundary of a tet mesh).
struct TriMesh {
  std::vector<Vec3d> X;                   ///< #V
  std::vector<std::array<Index, 3>> tris;  ///< #F, counter-clockwise seen from outside
};

/// Springs over a set of vertices (chains, mass-spring cloth).
struct SpringMesh {
  std::vector<Vec3d> X;                     ///< #V
  std::vector<std::array<Index, 2>> edges;  ///< #E
};

/// Checks indices, repeated vertices, finite coordinates and (for tets) positive rest volume.
/// Throws InvalidInput naming the element, e.g. "tet 12: vertex index 500 out of range
/// [0, 400)". `name` prefixes the message (a file name or a body name).
void validate(const TetMesh& m, const std::string& name = "tet mesh");
/// The same checks for a triangle mesh, and each triangle's area above 1e-12 · (mean edge)².
void validate(const TriMesh& m, const std::string& name = "triangle mesh");
/// The same checks for springs, and each rest length above 1e-12 · the vertices' bounding-box
/// diagonal.
void validate(const SpringMesh& m, const std::string& name = "spring mesh");

/// Boundary triangles of a tet mesh (faces used by one tet), oriented outwards, indexing the
/// tet mesh's vertices.
std::vector<std::array<Index, 3>> boundary_triangles(const TetMesh& m);

/// Bending hinges of a triangle mesh: for every interior edge shared by two consistently
/// oriented triangles (v0, v1, v2) and (v1, v0, v3), the hinge {v0, v1, v2, v3}. Boundary and
/// non-manifold edges get none. Sorted by edge.
std::vector<std::array<Index, 4>> interior_hinges(const TriMesh& m);

}  // namespace vbd
