// Writes a large synthetic uint8 volume to disk, slab by slab (never the whole volume in
// memory): a sum of random Gaussian blobs, a smooth field whose isosurfaces look like
// blobby organic shapes. The out-of-core benchmarks (bench/out_of_core.sh) brick and
// extract it.
//
//   gen_gaussian_volume --size N [--blobs K] [--seed S] -o OUT.raw
//
// Each blob is separable, exp(-|p-c|^2 / 2 s^2) = gx(x) gy(y) gz(z), so a voxel costs one
// multiply-add per blob that reaches its row.
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace {

struct Blob {
  double c[3], sigma, weight;
};

[[noreturn]] void usage() {
  std::fprintf(stderr, "usage: gen_gaussian_volume --size N [--blobs K] [--seed S] -o OUT.raw\n");
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::int64_t n = 0;
  int blobs = 64;
  unsigned seed = 1;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) usage();
    if (a == "--size") n = std::atoll(argv[++i]);
    else if (a == "--blobs") blobs = std::atoi(argv[++i]);
    else if (a == "--seed") seed = unsigned(std::atoi(argv[++i]));
    else if (a == "-o") out = argv[++i];
    else usage();
  }
  if (n < 2 || blobs < 1 || out.empty()) usage();

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Blob> blob(static_cast<std::size_t>(blobs));
  for (Blob& b : blob) {
    for (double& c : b.c) c = (0.1 + 0.8 * unit(rng)) * double(n);
    b.sigma = (0.03 + 0.07 * unit(rng)) * double(n);
    b.weight = 0.6 + 0.8 * unit(rng);
  }
  // Per blob and axis, the 1-D factor at every sample.
  std::vector<std::vector<float>> factor(3 * blob.size(), std::vector<float>(std::size_t(n)));
  for (std::size_t k = 0; k < blob.size(); ++k)
    for (int a = 0; a < 3; ++a)
      for (std::int64_t i = 0; i < n; ++i) {
        const double d = (double(i) - blob[k].c[a]) / blob[k].sigma;
        factor[3 * k + a][std::size_t(i)] = float((a == 0 ? blob[k].weight : 1.0) * std::exp(-0.5 * d * d));
      }

  const std::string temp = out + ".part";
  std::FILE* f = std::fopen(temp.c_str(), "wb");
  if (!f) {
    std::fprintf(stderr, "gen_gaussian_volume: cannot write %s\n", temp.c_str());
    return 1;
  }
  std::vector<std::uint8_t> slab(std::size_t(n * n));
  for (std::int64_t z = 0; z < n; ++z) {
    tbb::parallel_for(std::int64_t(0), n, [&](std::int64_t y) {
      std::vector<float> sum(std::size_t(n), 0.0f);
      for (std::size_t k = 0; k < blob.size(); ++k) {
        const float yz = factor[3 * k + 1][std::size_t(y)] * factor[3 * k + 2][std::size_t(z)];
        if (yz < 1e-4f) continue;  // this blob does not reach the row
        const float* gx = factor[3 * k].data();
        for (std::int64_t x = 0; x < n; ++x) sum[std::size_t(x)] += yz * gx[x];
      }
      std::uint8_t* row = slab.data() + y * n;
      for (std::int64_t x = 0; x < n; ++x) row[x] = std::uint8_t(std::lround(std::min(1.0f, sum[std::size_t(x)] / 1.5f) * 255.0f));
    });
    if (std::fwrite(slab.data(), 1, slab.size(), f) != slab.size()) {
      std::fprintf(stderr, "gen_gaussian_volume: write failed (disk full?)\n");
      std::fclose(f);
      std::remove(temp.c_str());
      return 1;
    }
  }
  if (std::fclose(f) != 0 || std::rename(temp.c_str(), out.c_str()) != 0) {
    std::fprintf(stderr, "gen_gaussian_volume: cannot finish %s\n", out.c_str());
    std::remove(temp.c_str());
    return 1;
  }
  return 0;
}
