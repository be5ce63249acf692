/// \file
/// Procedural meshes, so demos, tests and benchmarks need no files.
#pragma once

#include "vbd/mesh/mesh.hpp"

namespace vbd {

/// Axis-aligned box [origin, origin + size] split into nx × ny × nz cubes of 5 tets each
/// (alternating orientation so faces match), (nx+1)(ny+1)(nz+1) vertices.
TetMesh make_tet_box(int nx, int ny, int nz, const Vec3d& size, const Vec3d& origin = {});

/// Ball of radius r at `center`: a cube grid of `n` cells across, warped onto the ball
/// (each cube point moved radially so the grid's surface lands on the sphere).
TetMesh make_tet_ball(double radius, int n, const Vec3d& center = {});

/// Solid capsule along y (a character's limb or torso): a cylinder of `height` (>= 0, between
/// the hemispheres' centres) capped by hemispheres of `radius`, total height height + 2·radius,
/// centred at `center`. `n` (even, in [2, 4096]) cells across its diameter, n/2 along each cap
/// and round(n·height / (2·radius)) along the cylinder (at least 1 when height > 0); the grid is
/// warped as the ball's, and its boundary lies on the capsule.
TetMesh make_tet_capsule(double radius, double height, int n, const Vec3d& center = {});

/// The number of cells along that capsule's axis (its grid is n × axis × n cells); -1 for
/// arguments make_tet_capsule refuses (radius not > 0, height not finite and >= 0, n not even
/// in [2, 4096], more than 1e6 cells along the cylinder).
long long tet_capsule_axis_cells(double radius, double height, int n);

/// Chain of `num_springs` springs hanging from `top` along `direction`, each of rest length
/// `segment`: num_springs + 1 vertices.
SpringMesh make_spring_chain(int num_springs, double segment, const Vec3d& top = {},
                             const Vec3d& direction = {{0.0, -1.0, 0.0}});

/// Regular cloth grid of nx × ny quads (2 triangles each) in the plane through `origin`
/// spanned by `axis_u` (length size_u) and `axis_v` (length size_v).
TriMesh make_cloth_grid(int nx, int ny, double size_u, double size_v, const Vec3d& origin = {},
                        const Vec3d& axis_u = {{1.0, 0.0, 0.0}},
                        const Vec3d& axis_v = {{0.0, 0.0, 1.0}});

// ---- closed surfaces (colliders, collision proxies, characters) ------------------------
// Triangles counter-clockwise seen from outside; every edge is shared by exactly two of them.
// InvalidInput names the builder and the argument out of range.

/// Axis-aligned box [lo, hi] (hi > lo on every axis): 8 vertices, 12 triangles.
TriMesh make_box_surface(const Vec3d& lo, const Vec3d& hi);

/// Icosphere: the icosahedron subdivided `subdivisions` times (in [0, 7]), the new vertices
/// pushed onto the sphere: 10·4^s + 2 vertices, 20·4^s triangles.
TriMesh make_icosphere(double radius, int subdivisions, const Vec3d& center = {});

/// UV sphere: `rings` bands of latitude (>= 2) and `segments` of longitude (>= 3), poles on
/// the y axis: 2 + (rings − 1)·segments vertices.
TriMesh make_uv_sphere(double radius, int rings, int segments, const Vec3d& center = {});

/// Closed cylinder along y, `height` tall (> 0), centred at `center`: `segments` (>= 3)
/// around, `bands` (>= 1) along its side, flat caps fanned from their centre vertices.
TriMesh make_cylinder_surface(double radius, double height, int segments, int bands = 1,
                              const Vec3d& center = {});

/// Capsule along y: a cylinder of `height` (>= 0, the distance between the hemispheres'
/// centres) capped by hemispheres of `radius`, each of `cap_rings` (>= 1) bands; `segments`
/// (>= 3) around. Total height height + 2·radius.
TriMesh make_capsule_surface(double radius, double height, int segments, int cap_rings,
                             const Vec3d& center = {});

}  // namespace vbd
