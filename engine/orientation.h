// Where a volume's samples are in world space (edgegroups.h, VolumeView): sample
// (i, j, k) at origin + D ((i, j, k) * spacing), D the direction matrix. The kernels
// work in the axis-aligned frame origin + (i, j, k) * spacing; the functions here check a
// placement and move meshes from that frame to world space:
//   positions  p -> origin + D (p - origin)
//   normals    n -> D^-T n, renormalised (the gradient of the moved field)
//   triangles  reversed when det(D) < 0 (a mirror flips the winding), so every
//              triangle's normal still points toward decreasing values,
// and, on request, reversed once more with normals negated: the other orientation
// (outward for a level set, which is negative inside).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "edgegroups/edgegroups.h"

namespace eg {

// Why a placement is unusable, or nullopt: spacing not finite or below FLT_MIN (meshes
// are written as floats), an origin or direction not finite, a direction that is
// singular, or a world position of some sample that a float cannot hold.
std::optional<std::string> placement_problem(const Dims& dims, const Vec3& spacing, const Vec3& origin,
                                             const Mat3& direction);

// How a mesh leaves the kernels' frame. identity() when nothing changes.
class Orientation {
 public:
  Orientation(const Vec3& origin, const Mat3& direction, bool reverse);
  bool identity() const { return identity_; }

  // The whole mesh, in place.
  void apply(Mesh& mesh) const;
  // `count` vertices' positions or normals (3 floats each) from in to out (may be in).
  void positions(const float* in, std::size_t count, float* out) const;
  void normals(const float* in, std::size_t count, float* out) const;
  // Whether triangles (a, b, c) become (a, c, b).
  bool flips_winding() const { return flip_; }

 private:
  Vec3 origin_;
  Mat3 d_, normal_;  // D and the normal map (D^-T, negated when reversing)
  bool flip_ = false;
  bool moves_ = false;  // positions change (D is not the identity)
  bool identity_ = true;
};

// The world-to-index map of a view, for samplers of extracted meshes (isovalue error).
class WorldToIndex {
 public:
  explicit WorldToIndex(const VolumeView& view);
  // Index-space coordinates (fractional) of world point p.
  Vec3 operator()(const float* p) const;

 private:
  Vec3 origin_, inv_spacing_;
  Mat3 inverse_;  // D^-1
};

// A sink that passes pieces on to `inner` in world space (ids and order unchanged; a
// plain forwarder when the orientation is the identity).
std::unique_ptr<MeshSink> oriented_sink(MeshSink& inner, const Orientation& orientation);

}  // namespace eg
