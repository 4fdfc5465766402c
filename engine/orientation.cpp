#include "engine/orientation.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <utility>

namespace eg {

namespace {

double det(const Mat3& m) {
  return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

// The inverse by the adjugate; the caller checked det != 0.
Mat3 inverse(const Mat3& m) {
  const double d = det(m);
  return {(m[4] * m[8] - m[5] * m[7]) / d, (m[2] * m[7] - m[1] * m[8]) / d, (m[1] * m[5] - m[2] * m[4]) / d,
          (m[5] * m[6] - m[3] * m[8]) / d, (m[0] * m[8] - m[2] * m[6]) / d, (m[2] * m[3] - m[0] * m[5]) / d,
          (m[3] * m[7] - m[4] * m[6]) / d, (m[1] * m[6] - m[0] * m[7]) / d, (m[0] * m[4] - m[1] * m[3]) / d};
}

Mat3 transpose(const Mat3& m) { return {m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]}; }

std::string vec_text(const Vec3& v) {
  char s[96];
  std::snprintf(s, sizeof s, "%g %g %g", v[0], v[1], v[2]);
  return s;
}

}  // namespace

std::optional<std::string> placement_problem(const Dims& dims, const Vec3& spacing, const Vec3& origin,
                                             const Mat3& direction) {
  for (double s : spacing)
    if (!std::isfinite(s) || !(s >= FLT_MIN))
      return "spacing must be finite and at least 1.2e-38 (the smallest normal float: positions are floats), got " +
             vec_text(spacing);
  for (double o : origin)
    if (!std::isfinite(o)) return "origin must be finite, got " + vec_text(origin);
  for (double d : direction)
    if (!std::isfinite(d)) return "the direction matrix must be finite";
  // Columns are unit directions by convention; a singular matrix has no orientation.
  double scale = 0;
  for (double d : direction) scale = std::max(scale, std::fabs(d));
  if (!(std::fabs(det(direction)) > 1e-12 * scale * scale * scale))
    return "the direction matrix is singular (its axes are not independent)";
  // The farthest any sample gets from 0 along each world axis, bounded.
  for (int r = 0; r < 3; ++r) {
    double reach = std::fabs(origin[r]);
    for (int a = 0; a < 3; ++a) reach += std::fabs(direction[3 * r + a]) * spacing[a] * double(std::max<std::int64_t>(dims[a] - 1, 0));
    if (!(reach <= double(FLT_MAX) / 2))
      return "spacing " + vec_text(spacing) + " and origin " + vec_text(origin) +
             " put samples beyond what a float holds (|coordinate| > 1.7e38)";
  }
  return std::nullopt;
}

Orientation::Orientation(const Vec3& origin, const Mat3& direction, bool reverse)
    : origin_(origin), d_(direction) {
  const bool mirror = det(direction) < 0;
  flip_ = mirror != reverse;
  normal_ = transpose(inverse(direction));
  if (reverse)
    for (double& x : normal_) x = -x;
  moves_ = direction != kIdentity;
  identity_ = !moves_ && !reverse;
}

void Orientation::positions(const float* in, std::size_t count, float* out) const {
  if (!moves_) {
    if (out != in) std::copy(in, in + 3 * count, out);
    return;
  }
  for (std::size_t v = 0; v < count; ++v, in += 3, out += 3) {
    const double p[3] = {double(in[0]) - origin_[0], double(in[1]) - origin_[1], double(in[2]) - origin_[2]};
    for (int r = 0; r < 3; ++r)
      out[r] = float(origin_[r] + d_[3 * r] * p[0] + d_[3 * r + 1] * p[1] + d_[3 * r + 2] * p[2]);
  }
}

void Orientation::normals(const float* in, std::size_t count, float* out) const {
  for (std::size_t v = 0; v < count; ++v, in += 3, out += 3) {
    double n[3];
    for (int r = 0; r < 3; ++r) n[r] = normal_[3 * r] * in[0] + normal_[3 * r + 1] * in[1] + normal_[3 * r + 2] * in[2];
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int r = 0; r < 3; ++r) out[r] = len > 0 ? float(n[r] / len) : 0.0f;  // a zero normal stays zero
  }
}

void Orientation::apply(Mesh& mesh) const {
  if (identity_) return;
  constexpr std::size_t kGrain = 1 << 14;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.vertex_count(), kGrain), [&](const auto& r) {
    float* p = mesh.positions.data() + 3 * r.begin();
    positions(p, r.size(), p);
    if (!mesh.normals.empty()) {
      float* n = mesh.normals.data() + 3 * r.begin();
      normals(n, r.size(), n);
    }
  });
  if (flip_)
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.triangle_count(), kGrain), [&](const auto& r) {
      for (std::size_t t = r.begin(); t != r.end(); ++t) std::swap(mesh.triangles[3 * t + 1], mesh.triangles[3 * t + 2]);
    });
}

WorldToIndex::WorldToIndex(const VolumeView& view) : origin_(view.origin), inverse_(inverse(view.direction)) {
  for (int a = 0; a < 3; ++a) inv_spacing_[a] = 1.0 / view.spacing[a];
}

Vec3 WorldToIndex::operator()(const float* p) const {
  const double q[3] = {double(p[0]) - origin_[0], double(p[1]) - origin_[1], double(p[2]) - origin_[2]};
  Vec3 u;
  for (int a = 0; a < 3; ++a)
    u[a] = (inverse_[3 * a] * q[0] + inverse_[3 * a + 1] * q[1] + inverse_[3 * a + 2] * q[2]) * inv_spacing_[a];
  return u;
}

namespace {

class OrientedSink final : public MeshSink {
 public:
  OrientedSink(MeshSink& inner, const Orientation& orientation) : inner_(inner), orientation_(orientation) {}

  void append(const MeshPiece& piece) override {
    positions_.resize(3 * piece.vertex_count);
    orientation_.positions(piece.positions, piece.vertex_count, positions_.data());
    MeshPiece out = piece;
    out.positions = positions_.data();
    if (piece.normals) {
      normals_.resize(3 * piece.vertex_count);
      orientation_.normals(piece.normals, piece.vertex_count, normals_.data());
      out.normals = normals_.data();
    }
    if (orientation_.flips_winding()) {
      triangles_.assign(piece.triangles, piece.triangles + 3 * piece.triangle_count);
      for (std::size_t t = 0; t < piece.triangle_count; ++t) std::swap(triangles_[3 * t + 1], triangles_[3 * t + 2]);
      out.triangles = triangles_.data();
    }
    inner_.append(out);
  }
  void finish() override { inner_.finish(); }

 private:
  MeshSink& inner_;
  Orientation orientation_;
  Buffer<float> positions_, normals_;
  Buffer<std::uint32_t> triangles_;
};

// Passes everything through untouched.
class ForwardingSink final : public MeshSink {
 public:
  explicit ForwardingSink(MeshSink& inner) : inner_(inner) {}
  void append(const MeshPiece& piece) override { inner_.append(piece); }
  void finish() override { inner_.finish(); }

 private:
  MeshSink& inner_;
};

}  // namespace

std::unique_ptr<MeshSink> oriented_sink(MeshSink& inner, const Orientation& orientation) {
  if (orientation.identity()) return std::make_unique<ForwardingSink>(inner);
  return std::make_unique<OrientedSink>(inner, orientation);
}

}  // namespace eg
