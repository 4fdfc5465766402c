#include "synthetic_fields.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace egbench {

std::optional<Field> parse_field(std::string_view name) noexcept {
  if (name == "sphere") return Field::Sphere;
  if (name == "gyroid") return Field::Gyroid;
  if (name == "noisy") return Field::Noisy;
  return std::nullopt;
}

const char* field_name(Field field) noexcept {
  switch (field) {
    case Field::Sphere: return "sphere";
    case Field::Gyroid: return "gyroid";
    case Field::Noisy: return "noisy";
  }
  return "?";
}

eg::VoxelType field_type(Field field) noexcept {
  return field == Field::Noisy ? eg::VoxelType::UInt8 : eg::VoxelType::Float32;
}

double field_isovalue(Field field) noexcept {
  return field == Field::Noisy ? kNoisyIsovalue : 0.0;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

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
  const double w = 2.0 * kPi / kGyroidPeriod;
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

// splitmix64: a fixed, portable mixer, so the noisy field is the same with any standard
// library (std::normal_distribution's output is not specified).
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A uniform double in (0, 1) from 53 bits.
double unit_open(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

struct Blob {
  double centre[3];
  double sigma;
  double weight;
};

// Blob centres in [0.15, 0.85] of each axis, sigmas 4-9 % of the smallest dim, weights
// 0.7-1.3: shapes scale with the grid, so 512^3 is the same scene at twice the resolution.
std::vector<Blob> noisy_blobs(const eg::Dims& d) {
  std::vector<Blob> blobs(kNoisyBlobs);
  std::uint64_t counter = kNoisySeed;
  auto next = [&counter] { return unit_open(mix64(counter++)); };
  const double smallest = static_cast<double>(std::min({d[0], d[1], d[2]}));
  for (Blob& b : blobs) {
    for (int a = 0; a < 3; ++a) b.centre[a] = (0.15 + 0.7 * next()) * static_cast<double>(d[a] - 1);
    b.sigma = (0.04 + 0.05 * next()) * smallest;
    b.weight = 0.7 + 0.6 * next();
  }
  return blobs;
}

// value = background + (plateau - background) * min(1, sum of weight * gaussian) + noise,
// rounded to nearest and clamped to [0, 255]. The noise of a voxel depends only on its
// row and column (Box-Muller on one hashed pair per two voxels of a row), not on the
// order of generation.
void fill_noisy(const eg::Dims& d, std::uint8_t* out) {
  const std::vector<Blob> blobs = noisy_blobs(d);
  // Each blob is separable: exp(-|p - c|^2 / 2 s^2) = gx(x) gy(y) gz(z), weight in gx.
  std::vector<std::vector<double>> factor(3 * blobs.size());
  for (std::size_t b = 0; b < blobs.size(); ++b) {
    for (int a = 0; a < 3; ++a) {
      std::vector<double>& f = factor[3 * b + static_cast<std::size_t>(a)];
      f.resize(static_cast<std::size_t>(d[a]));
      for (std::int64_t i = 0; i < d[a]; ++i) {
        const double t = (static_cast<double>(i) - blobs[b].centre[a]) / blobs[b].sigma;
        f[static_cast<std::size_t>(i)] = (a == 0 ? blobs[b].weight : 1.0) * std::exp(-0.5 * t * t);
      }
    }
  }
  const std::int64_t pairs_per_row = (d[0] + 1) / 2;
  std::vector<double> sum(static_cast<std::size_t>(d[0]));
  for (std::int64_t k = 0; k < d[2]; ++k) {
    for (std::int64_t j = 0; j < d[1]; ++j) {
      std::fill(sum.begin(), sum.end(), 0.0);
      for (std::size_t b = 0; b < blobs.size(); ++b) {
        const double yz = factor[3 * b + 1][static_cast<std::size_t>(j)] *
                          factor[3 * b + 2][static_cast<std::size_t>(k)];
        if (yz < 1e-6) continue;  // the blob does not reach this row
        const std::vector<double>& gx = factor[3 * b];
        for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += yz * gx[i];
      }
      const std::int64_t row_index = k * d[1] + j;
      std::uint8_t* row = out + row_index * d[0];
      for (std::int64_t p = 0; p < pairs_per_row; ++p) {
        const std::uint64_t h = mix64(kNoisySeed ^ mix64(static_cast<std::uint64_t>(row_index * pairs_per_row + p)));
        const double radius = std::sqrt(-2.0 * std::log(unit_open(h)));
        const double angle = 2.0 * kPi * unit_open(mix64(h));
        const double noise[2] = {radius * std::cos(angle), radius * std::sin(angle)};
        for (int q = 0; q < 2 && 2 * p + q < d[0]; ++q) {
          const std::size_t i = static_cast<std::size_t>(2 * p + q);
          const double v = kNoisyBackground + (kNoisyPlateau - kNoisyBackground) * std::min(1.0, sum[i]) +
                           kNoisySigma * noise[q];
          row[i] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
        }
      }
    }
  }
}

}  // namespace

eg::Volume make_field(Field field, const eg::Dims& dims) {
  eg::Volume v;
  v.dims = dims;
  v.type = field_type(field);
  v.bytes.resize(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]) * eg::voxel_size(v.type));
  switch (field) {
    case Field::Sphere: fill_sphere(dims, reinterpret_cast<float*>(v.bytes.data())); break;
    case Field::Gyroid: fill_gyroid(dims, reinterpret_cast<float*>(v.bytes.data())); break;
    case Field::Noisy: fill_noisy(dims, v.bytes.data()); break;
  }
  return v;
}

}  // namespace egbench
