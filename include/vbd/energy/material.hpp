/// \file
/// Material input as users give it (Young's modulus, Poisson ratio, density) and the
/// conversions to the Lamé parameters the energies use.
#pragma once

#include <cmath>
#include <string>

#include "vbd/core/error.hpp"

namespace vbd {

/// Lamé parameters of an isotropic material, Pa.
struct Lame {
  double mu;      ///< shear modulus μ
  double lambda;  ///< first Lamé parameter λ
};

/// 3D Lamé parameters: μ = E/(2(1+ν)), λ = Eν/((1+ν)(1−2ν)).
inline Lame lame_from_young_poisson(double E, double nu) {
  return {E / (2.0 * (1.0 + nu)), E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))};
}

/// Plane-stress Lamé parameters for membranes: μ as in 3D, λ = Eν/(1−ν²).
inline Lame lame_plane_stress(double E, double nu) {
  return {E / (2.0 * (1.0 + nu)), E * nu / (1.0 - nu * nu)};
}

/// Elastic energy of a solid's tetrahedra: StableNeoHookeanTet (stable_neo_hookean) or
/// StVKTet (stvk).
enum class SolidModel { stable_neo_hookean, stvk };

/// Solid (tetrahedral mesh) material; validate() checks it.
struct SolidMaterial {
  double youngs_modulus = 1.0e6;  ///< Pa
  double poisson_ratio = 0.3;     ///< in [0, 0.5)
  double density = 1000.0;        ///< kg/m³
  double damping = 0.0;           ///< Rayleigh stiffness-proportional k_d, seconds
  SolidModel model = SolidModel::stable_neo_hookean;  ///< energy of the tetrahedra
};

/// In-plane (membrane) energy of a cloth's triangles: StVKMembrane (stvk) or
/// NeoHookeanMembrane (neo_hookean).
enum class MembraneModel { stvk, neo_hookean };

/// Cloth / thin shell material.
struct ClothMaterial {
  double youngs_modulus = 1.0e6;  ///< Pa
  double poisson_ratio = 0.3;     ///< in [0, 0.5)
  double thickness = 1.0e-3;      ///< m
  double areal_density = 0.1;     ///< kg/m²
  double damping = 0.0;           ///< Rayleigh k_d, seconds (membranes and bending)
  MembraneModel model = MembraneModel::stvk;  ///< membrane energy of the triangles
  /// Stiffness k of the dihedral bending elements, N·m. Negative: from the plate bending
  /// modulus, k = D/2 with D = E t³/(12(1−ν²)) (reproduces cylindrical bending, see
  /// dihedral_bending.hpp). 0: no bending elements at all.
  double bending_stiffness = -1.0;
  bool flat_rest = false;     ///< rest angles 0 (a flat cloth) instead of the rest shape's
  double tear_stretch = 0.0;  ///< largest principal stretch a triangle survives; 0: never tears
};

/// What Model::add_spring_mesh was given for a spring mesh body (Model::Body::material).
struct SpringMeshMaterial {
  double vertex_mass = 0.0;  ///< kg per vertex
  double stiffness = 0.0;    ///< k, N/m
  double damping = 0.0;      ///< Rayleigh k_d, seconds
};

/// The hinge stiffness k the cloth's bending elements get, N·m: m.bending_stiffness when it is
/// ≥ 0 (0: no bending elements), else D/2 = E t³/(24(1−ν²)).
inline double bending_stiffness_of(const ClothMaterial& m) {
  if (m.bending_stiffness >= 0) return m.bending_stiffness;
  const double t = m.thickness, nu = m.poisson_ratio;
  return 0.5 * m.youngs_modulus * t * t * t / (12.0 * (1.0 - nu * nu));
}

namespace detail {
/// Checks shared by every material: Young's modulus, Poisson ratio, damping.
[[noreturn]] inline void bad_material(const std::string& where, const char* what, double v,
                                      const char* expected) {
  throw InvalidInput(where + ": " + what + " = " + std::to_string(v) + ", expected " + expected);
}
inline void validate_elastic(double E, double nu, double damping, const std::string& where) {
  if (!std::isfinite(E) || E <= 0) bad_material(where, "youngs_modulus", E, "a finite value > 0");
  if (!std::isfinite(nu) || nu < 0 || nu >= 0.5)
    bad_material(where, "poisson_ratio", nu, "a value in [0, 0.5)");
  if (!std::isfinite(damping) || damping < 0)
    bad_material(where, "damping", damping, "a finite value >= 0");
}
inline void validate_positive(double v, const char* what, const std::string& where) {
  if (!std::isfinite(v) || v <= 0) bad_material(where, what, v, "a finite value > 0");
}
}  // namespace detail

/// Throws InvalidInput, its message prefixed by `where`, unless E > 0, ν ∈ [0, 0.5), damping
/// ≥ 0, thickness > 0 and areal density > 0 (all finite), bending_stiffness is finite and
/// tear_stretch is 0 or > 1.
inline void validate(const ClothMaterial& m, const std::string& where) {
  detail::validate_elastic(m.youngs_modulus, m.poisson_ratio, m.damping, where);
  detail::validate_positive(m.thickness, "thickness", where);
  detail::validate_positive(m.areal_density, "areal_density", where);
  if (!std::isfinite(m.bending_stiffness))
    detail::bad_material(where, "bending_stiffness", m.bending_stiffness,
                         "a finite value (negative: from E and thickness)");
  if (!std::isfinite(m.tear_stretch) || (m.tear_stretch != 0 && m.tear_stretch <= 1))
    detail::bad_material(where, "tear_stretch", m.tear_stretch, "0 (never) or a stretch > 1");
}

/// Throws InvalidInput, its message prefixed by `where`, unless E > 0, ν ∈ [0, 0.5),
/// damping ≥ 0 and density > 0 (all finite).
inline void validate(const SolidMaterial& m, const std::string& where) {
  detail::validate_elastic(m.youngs_modulus, m.poisson_ratio, m.damping, where);
  detail::validate_positive(m.density, "density", where);
}

}  // namespace vbd
