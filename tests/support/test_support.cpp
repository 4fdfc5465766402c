#include "support/test_support.h"

#include <dirent.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace eg::test {

TempDir::TempDir() {
  char tmpl[] = "/tmp/eg_test_XXXXXX";
  if (!mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  const std::string cmd = "chmod -R u+w '" + path_ + "' 2>/dev/null; rm -rf '" + path_ + "'";
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "could not remove %s\n", path_.c_str());
}

Mesh mesh_of(const std::vector<std::array<float, 3>>& corners) {
  Mesh m;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    for (float c : corners[i]) m.positions.push_back(c);
    m.triangles.push_back(std::uint32_t(i));
  }
  return m;
}

std::vector<float> sample_field(const Dims& dims, const std::function<float(double, double, double)>& f) {
  std::vector<float> v(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  std::size_t i = 0;
  for (std::int64_t z = 0; z < dims[2]; ++z)
    for (std::int64_t y = 0; y < dims[1]; ++y)
      for (std::int64_t x = 0; x < dims[0]; ++x) v[i++] = f(double(x), double(y), double(z));
  return v;
}

std::vector<float> sphere_field(const Dims& dims, const Vec3& c, double r) {
  return sample_field(dims, [&](double x, double y, double z) {
    return float(std::sqrt((x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2])) - r);
  });
}

std::vector<float> torus_field(const Dims& dims, const Vec3& c, double major, double minor) {
  return sample_field(dims, [&](double x, double y, double z) {
    const double dx = x - c[0], dy = y - c[1], dz = z - c[2];
    const double q = std::sqrt(dx * dx + dy * dy) - major;
    return float(std::sqrt(q * q + dz * dz) - minor);
  });
}

std::vector<float> wavy_field(const Dims& dims) {
  return sample_field(dims, [](double x, double y, double z) {
    return float(std::sin(0.3 * x) * std::cos(0.27 * y) + std::sin(0.31 * y) * std::cos(0.22 * z) +
                 std::sin(0.25 * z) * std::cos(0.33 * x));
  });
}

std::vector<float> noisy_field(const Dims& dims) {
  std::vector<float> field(std::size_t(dims[0] * dims[1] * dims[2]));
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.35f);
  for (std::int64_t z = 0; z < dims[2]; ++z)
    for (std::int64_t y = 0; y < dims[1]; ++y)
      for (std::int64_t x = 0; x < dims[0]; ++x)
        field[std::size_t(x + dims[0] * (y + dims[1] * z))] =
            float(std::sin(0.31 * x) + std::cos(0.27 * y) + std::sin(0.11 * z + 0.2 * x)) + noise(rng);
  return field;
}

std::vector<std::uint8_t> rounded_distance_field(const Dims& dims, const Vec3& c) {
  const auto d = sample_field(dims, [&](double x, double y, double z) {
    return float(std::lround(std::sqrt((x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]))));
  });
  return std::vector<std::uint8_t>(d.begin(), d.end());
}

std::string ball_bytes(const Dims& dims, const std::function<double(std::int64_t, std::int64_t, std::int64_t)>& noise) {
  std::string bytes(std::size_t(dims[0] * dims[1] * dims[2]), '\0');
  std::size_t i = 0;
  for (std::int64_t z = 0; z < dims[2]; ++z)
    for (std::int64_t y = 0; y < dims[1]; ++y)
      for (std::int64_t x = 0; x < dims[0]; ++x, ++i) {
        const double r = std::sqrt(double((x - 40) * (x - 40) + (y - 40) * (y - 40) + (z - 40) * (z - 40)));
        bytes[i] = char(std::uint8_t(std::clamp(100.0 + 12.0 * (20.0 - r) + noise(x, y, z), 0.0, 255.0)));
      }
  return bytes;
}

bool identical(const Mesh& a, const Mesh& b) {
  return a.positions == b.positions && a.triangles == b.triangles && a.normals == b.normals && a.face_groups == b.face_groups &&
         a.values == b.values;
}

VolumeView view_of(const std::vector<float>& field, const Dims& dims, Vec3 spacing, Vec3 origin) {
  return VolumeView{field.data(), dims, VoxelType::Float32, spacing, origin};
}

CliResult run_cli(const std::string& args) { return run_command(std::string("'") + EG_CLI + "' " + args); }

CliResult run_command(const std::string& command) {
  TempDir tmp;
  const std::string out = tmp.file("stdout"), err = tmp.file("stderr");
  const std::string cmd = command + " >'" + out + "' 2>'" + err + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

std::string shared_data(const std::string& name) {
  const std::string p = std::string(EG_SHARED_DATA_DIR) + "/" + name;
  return file_exists(p) ? p : std::string();
}

bool file_exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  if (!f) throw std::runtime_error("cannot write " + path);
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> list_dir(const std::string& path) {
  std::vector<std::string> names;
  if (DIR* d = opendir(path.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n != "." && n != "..") names.push_back(n);
    }
    closedir(d);
  }
  return names;
}

}  // namespace eg::test
