// Draws the radius-ratio histograms of two or more meshes into one PNG (log-scale
// counts, 50 bins over [0, 1]), for the README's quality/speed trade-off picture.
// Usage: plot_quality_histogram OUT.png MESH1 [MESH2 ...]
// Colours in order: red, blue, green, orange. Vertical grid lines every 0.1 of q;
// horizontal ones at each power of ten of the triangle count.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/quality.h"

namespace {

constexpr int kWidth = 800, kHeight = 400, kMargin = 30, kBins = 50;
using Rgb = std::array<unsigned char, 3>;

struct Image {
  std::vector<unsigned char> pixels = std::vector<unsigned char>(std::size_t(kWidth) * kHeight * 3, 255);
  void set(int x, int y, Rgb c, double alpha = 1.0) {
    if (x < 0 || y < 0 || x >= kWidth || y >= kHeight) return;
    unsigned char* p = &pixels[(std::size_t(y) * kWidth + x) * 3];
    for (int k = 0; k < 3; ++k) p[k] = static_cast<unsigned char>(p[k] * (1 - alpha) + c[k] * alpha);
  }
};

void put_u32(std::string& s, std::uint32_t v) {
  for (int k = 3; k >= 0; --k) s += char((v >> (8 * k)) & 255);
}

void chunk(std::string& png, const char* type, const std::string& data) {
  put_u32(png, std::uint32_t(data.size()));
  const std::string body = std::string(type, 4) + data;
  png += body;
  put_u32(png, std::uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
}

std::string encode_png(const Image& img) {
  std::string raw;
  for (int y = 0; y < kHeight; ++y) {
    raw += char(0);  // filter: none
    raw.append(reinterpret_cast<const char*>(&img.pixels[std::size_t(y) * kWidth * 3]), std::size_t(kWidth) * 3);
  }
  uLongf size = compressBound(uLong(raw.size()));
  std::string z(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(z.data()), &size, reinterpret_cast<const Bytef*>(raw.data()), uLong(raw.size()), 9) != Z_OK)
    throw std::runtime_error("zlib failed");
  z.resize(size);
  std::string ihdr;
  put_u32(ihdr, kWidth);
  put_u32(ihdr, kHeight);
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB
  std::string png = "\x89PNG\r\n\x1a\n";
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", "");
  return png;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: plot_quality_histogram OUT.png MESH1 [MESH2 ...]\n";
    return 2;
  }
  try {
    const Rgb colours[] = {{220, 40, 40}, {40, 80, 220}, {30, 160, 60}, {240, 150, 20}};
    std::vector<std::array<double, kBins>> hist;
    double top = 1;
    for (int i = 2; i < argc; ++i) {
      const eg::Mesh mesh = eg::read_mesh(argv[i]);
      std::array<double, kBins> h{};
      for (double q : eg::triangle_qualities(mesh)) h[std::min(kBins - 1, int(q * kBins))] += 1;
      for (double c : h) top = std::max(top, c);
      hist.push_back(h);
    }
    Image img;
    const int plot_w = kWidth - 2 * kMargin, plot_h = kHeight - 2 * kMargin;
    const double decades = std::ceil(std::log10(top));
    auto y_of = [&](double count) { return kHeight - kMargin - int(plot_h * std::log10(1 + count) / (decades + 0.05)); };
    for (int d = 0; d <= decades; ++d)
      for (int x = kMargin; x < kWidth - kMargin; ++x) img.set(x, y_of(std::pow(10.0, d) - 1), {200, 200, 200});
    for (int t = 0; t <= 10; ++t)
      for (int y = kMargin; y < kHeight - kMargin; ++y) img.set(kMargin + plot_w * t / 10, y, {200, 200, 200});
    for (std::size_t m = 0; m < hist.size(); ++m)
      for (int b = 0; b < kBins; ++b) {
        const int x0 = kMargin + plot_w * b / kBins, x1 = kMargin + plot_w * (b + 1) / kBins;
        for (int x = x0; x < x1; ++x)
          for (int y = y_of(hist[m][b]); y < kHeight - kMargin; ++y) img.set(x, y, colours[m % 4], 0.45);
      }
    for (int x = kMargin; x < kWidth - kMargin; ++x) img.set(x, kHeight - kMargin, {0, 0, 0});
    for (int y = kMargin; y <= kHeight - kMargin; ++y) img.set(kMargin, y, {0, 0, 0});
    std::ofstream f(argv[1], std::ios::binary);
    const std::string png = encode_png(img);
    f.write(png.data(), std::streamsize(png.size()));
    if (!f.flush()) throw std::runtime_error(std::string("cannot write ") + argv[1]);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "plot_quality_histogram: " << e.what() << "\n";
    return 1;
  }
}
