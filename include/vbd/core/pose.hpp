/// \file
/// A rigid pose x = R X + t of a collider (or any rigid frame), and its motion over a step.
///
/// Rotations are built from a rotation vector θ (axis × angle, rad) with Rodrigues' formula
///   R = I + sin‖θ‖ [k]× + (1 − cos‖θ‖) [k]×²,  k = θ/‖θ‖
/// (Murray, Li & Sastry, "A Mathematical Introduction to Robotic Manipulation", 1994, §2.2).
#pragma once

#include <cmath>
#include <string>

#include "vbd/core/error.hpp"
#include "vbd/core/types.hpp"

namespace vbd {

/// The rotation of angle ‖theta‖ about theta (rad); the identity for theta = 0.
inline Mat3d rotation_from_vector(const Vec3d& theta) {
  const double a = norm(theta);
  Mat3d R = Mat3d::identity();
  if (!(a > 0)) return R;
  const Vec3d k = (1.0 / a) * theta;
  const double s = std::sin(a), c1 = 1.0 - std::cos(a);
  const Mat3d K{{{0.0, -k[2], k[1]}, {k[2], 0.0, -k[0]}, {-k[1], k[0], 0.0}}};
  const Mat3d K2 = K * K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) += s * K(r, c) + c1 * K2(r, c);
  return R;
}

/// A rigid transform x = R X + t (the identity by default); validate() checks one.
struct Pose {
  Mat3d rotation = Mat3d::identity();  ///< R: orthonormal, det R = 1
  Vec3d translation{};                 ///< t, m

  /// The world position x = R X + t of the point X given in the frame (m).
  Vec3d apply(const Vec3d& X) const { return rotation * X + translation; }

  /// The pose after h seconds of motion at `linear_velocity` (of the frame's origin, m/s) and
  /// `angular_velocity` (world frame, rad/s), both constant over h: R ← exp(ω h) R, t ← t + v h.
  Pose advanced(const Vec3d& linear_velocity, const Vec3d& angular_velocity, double h) const {
    Pose p;
    p.rotation = rotation_from_vector(h * angular_velocity) * rotation;
    p.translation = translation + h * linear_velocity;
    return p;
  }

  /// The translation by t (m), with no rotation.
  static Pose translated(const Vec3d& t) {
    Pose p;
    p.translation = t;
    return p;
  }
  /// The rotation by ‖theta‖ about theta (rad), then the translation t.
  static Pose from_rotation_vector(const Vec3d& theta, const Vec3d& t = Vec3d{}) {
    Pose p;
    p.rotation = rotation_from_vector(theta);
    p.translation = t;
    return p;
  }
};

/// Throws InvalidInput (prefixed by `what`) unless the pose is finite and its rotation is a
/// rotation: RᵀR = I within 1e-6 per entry and det R > 0.
inline void validate(const Pose& p, const std::string& what) {
  for (int r = 0; r < 3; ++r) {
    if (!std::isfinite(p.translation[r]))
      throw InvalidInput(what + ": non-finite translation");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(p.rotation(r, c))) throw InvalidInput(what + ": non-finite rotation");
  }
  const Mat3d& R = p.rotation;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double d = 0.0;
      for (int k = 0; k < 3; ++k) d += R(k, a) * R(k, b);
      if (std::abs(d - (a == b ? 1.0 : 0.0)) > 1e-6)
        throw InvalidInput(what + ": the rotation is not orthonormal (R^T R differs from I by " +
                           std::to_string(std::abs(d - (a == b ? 1.0 : 0.0))) + " at (" +
                           std::to_string(a) + ", " + std::to_string(b) + "))");
    }
  const double det = R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1)) -
                     R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0)) +
                     R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0));
  if (!(det > 0)) throw InvalidInput(what + ": the rotation is a reflection (det R < 0)");
}

}  // namespace vbd
