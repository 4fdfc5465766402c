// Helpers shared by the tests: synthetic volumes, temporary directories, running the CLI.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg::test {

// A fresh directory under /tmp, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// f(x, y, z) sampled at integer grid points, x fastest.
std::vector<float> sample_field(const Dims& dims, const std::function<float(double, double, double)>& f);
// Signed distance to a sphere: negative inside. Isovalue 0.
std::vector<float> sphere_field(const Dims& dims, const Vec3& center, double radius);
// Signed distance to a torus around the z axis: negative inside. Isovalue 0.
std::vector<float> torus_field(const Dims& dims, const Vec3& center, double major, double minor);

// A smooth field with surface everywhere: sums of sin x cos y terms at odd frequencies.
std::vector<float> wavy_field(const Dims& dims);
// wavy terms with normal noise (sigma 0.35, a fixed seed): an open surface with bad
// triangles everywhere, where the default mode's repair pass has work in every brick.
std::vector<float> noisy_field(const Dims& dims);
// round(distance to centre) as uint8: many samples equal any small integer isovalue.
std::vector<std::uint8_t> rounded_distance_field(const Dims& dims, const Vec3& centre);
// uint8 samples of a ball of radius 20 around (40, 40, 40), x fastest: 100 + 12 (20 - r)
// + noise(x, y, z), clamped to [0, 255] (the .vdb tile tests' volume).
std::string ball_bytes(const Dims& dims, const std::function<double(std::int64_t, std::int64_t, std::int64_t)>& noise);
// A mesh from explicit corners, one triangle per three points (no shared vertices).
Mesh mesh_of(const std::vector<std::array<float, 3>>& corners);
// True when every array of the two meshes is identical.
bool identical(const Mesh& a, const Mesh& b);

VolumeView view_of(const std::vector<float>& field, const Dims& dims, Vec3 spacing = {1, 1, 1},
                   Vec3 origin = {0, 0, 0});

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
// Runs build/edgegroups with the given argument string (shell syntax).
CliResult run_cli(const std::string& args);
// Runs a shell command line, capturing its exit code, stdout and stderr.
CliResult run_command(const std::string& command);

// Path of a file in ../shared/data, or "" when the shared data is not there.
std::string shared_data(const std::string& name);

bool file_exists(const std::string& path);
void write_file(const std::string& path, const std::string& bytes);
std::string read_file(const std::string& path);
std::vector<std::string> list_dir(const std::string& path);

}  // namespace eg::test
