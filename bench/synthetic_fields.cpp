#include "synthetic_fields.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace egbench {

std::optional<Field> parse_field(std::string_view name) noexcept {
  if (name == "sphere") return Field::Sphere;
  if (name == "gyroid") return Field::Gyroid;
  return std::nullopt;
}

const char* field_name(Field field) noexcept {
  switch (field) {
    case Field::Sphere: return "sphere";
    case Field::Gyroid: return "gyroid";
  }
  return "?";
}

namespace {

void fill_sphere(const eg::Dims& d, float* out) {
  const double cx = 0.5 * static_cast<double>(d[0] - 1);
  const double cy = 0.5 * static_cast<double>(d[1] - 1);
  const double cz = 0.5 * static_cast<double>(d[2] - 1);
  const double radius = 0.4 * static_cast<double>(std::min({d[0], d[1], d[2]}) - 1);
  for (std::int64_t k = 0; k < d[2]; ++k) {
    const double dz = static_cast<double>(k) - cz;
    for (std::int64_t j = 0; j < d[1]; ++j) {
      const double dy = static_cast<double>(j) - cy;
      float* row = out + (k * d[1] + j) * d[0];
      for (std::int64_t i = 0; i < d[0]; ++i) {
        const double dx = static_cast<double>(i) - cx;
        row[i] = static_cast<float>(std::sqrt(dx * dx + dy * dy + dz * dz) - radius);
      }
    }
  }
}

// The gyroid is separable into per-axis sin/cos tables, so 512^3 takes well under a
// second to generate. Evaluation order is fixed: (a + b) + c in double, then rounded.
void fill_gyroid(const eg::Dims& d, float* out) {
  const double w = 2.0 * 3.14159265358979323846 / kGyroidPeriod;
  auto tables = [w](std::int64_t n, std::vector<double>& s, std::vector<double>& c) {
    s.resize(static_cast<std::size_t>(n));
    c.resize(static_cast<std::size_t>(n));
    for (std::int64_t i = 0; i < n; ++i) {
      s[static_cast<std::size_t>(i)] = std::sin(w * static_cast<double>(i));
      c[static_cast<std::size_t>(i)] = std::cos(w * static_cast<double>(i));
    }
  };
  std::vector<double> sx, cx, sy, cy, sz, cz;
  tables(d[0], sx, cx);
  tables(d[1], sy, cy);
  tables(d[2], sz, cz);
  for (std::int64_t k = 0; k < d[2]; ++k) {
    const double szk = sz[static_cast<std::size_t>(k)];
    const double czk = cz[static_cast<std::size_t>(k)];
    for (std::int64_t j = 0; j < d[1]; ++j) {
      const double syj = sy[static_cast<std::size_t>(j)];
      const double cyj = cy[static_cast<std::size_t>(j)];
      const double b = syj * czk;  // sin(y) cos(z): constant along the row
      float* row = out + (k * d[1] + j) * d[0];
      for (std::int64_t i = 0; i < d[0]; ++i) {
        const double a = sx[static_cast<std::size_t>(i)] * cyj;  // sin(x) cos(y)
        const double c = szk * cx[static_cast<std::size_t>(i)];   // sin(z) cos(x)
        row[i] = static_cast<float>((a + b) + c);
      }
    }
  }
}

}  // namespace

void fill_field(Field field, const eg::Dims& dims, float* out) {
  switch (field) {
    case Field::Sphere: fill_sphere(dims, out); return;
    case Field::Gyroid: fill_gyroid(dims, out); return;
  }
}

eg::Buffer<float> make_field(Field field, const eg::Dims& dims) {
  eg::Buffer<float> data;
  data.resize(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  fill_field(field, dims, data.data());
  return data;
}

}  // namespace egbench
