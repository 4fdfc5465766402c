#include "io/precomputed_mesh.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "engine/brick_grid.h"
#include "engine/grid_keys.h"
#include "engine/orientation.h"
#include "io/atomic_file.h"
#include "io/mesh_draco.h"

namespace eg::io {
namespace {

// Little-endian words (the format's; this code runs on little-endian hosts only, as the
// PLY writer does).
template <class T>
void put(std::string& out, T value) {
  static_assert(sizeof(T) == 4, "the manifest holds 32-bit words");
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

template <class T>
T take(std::string_view bytes, std::size_t& at, const std::string& path) {
  T value{};
  if (at + sizeof value > bytes.size())
    throw Error(ErrorCode::InvalidInput, path + ": the manifest ends early (at byte " + std::to_string(at) + ")");
  std::memcpy(&value, bytes.data() + at, sizeof value);
  at += sizeof value;
  return value;
}

std::string without_trailing_slashes(std::string dir) {
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  return dir;
}

std::string in_dir(const std::string& dir, const std::string& name) { return without_trailing_slashes(dir) + "/" + name; }

void write_whole(const std::string& path, const std::string& bytes) {
  AtomicFile file(path);
  file.write(bytes);
  file.commit();
}

void make_dir(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0777) == 0) return;
  const int err = errno;
  struct stat st {};
  if (err == EEXIST && ::stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return;
  throw Error(ErrorCode::IoError, "cannot write " + dir + "/: " +
                                      (err == EEXIST ? std::string("exists and is not a directory") : std::strerror(err)));
}

}  // namespace

PrecomputedGrid precomputed_grid(const VolumeInfo& info, std::int64_t brick, int bits) {
  if (bits != 10 && bits != 16)
    throw Error(ErrorCode::InvalidArgument,
                "neuroglancer meshes take 10 or 16 position bits (--draco-bits), not " + std::to_string(bits));
  PrecomputedGrid grid;
  grid.dims = info.dims;
  grid.brick = brick;
  grid.bits = bits;
  grid.spacing = info.spacing;
  grid.origin = info.origin;
  grid.direction = info.direction;
  return grid;
}

std::string encode_fragment(const PrecomputedGrid& grid, const Dims& coords, const float* positions,
                            const std::uint64_t* vertex_edges, const std::uint32_t* triangles,
                            std::size_t triangle_count, const std::string& path) {
  VolumeView frame;
  frame.spacing = grid.spacing;
  frame.origin = grid.origin;
  frame.direction = grid.direction;
  const WorldToIndex to_index(frame);
  QuantizationBox box;
  for (int a = 0; a < 3; ++a) box.origin[std::size_t(a)] = float(coords[std::size_t(a)] * grid.brick);
  box.range = float(grid.brick);

  Mesh fragment;
  std::unordered_map<std::uint32_t, std::uint32_t> local;  // the mesh's vertex id -> the fragment's
  local.reserve(triangle_count * 2);
  fragment.triangles.resize(3 * triangle_count);
  for (std::size_t i = 0; i < 3 * triangle_count; ++i) {
    const auto [it, added] = local.emplace(triangles[i], std::uint32_t(local.size()));
    fragment.triangles[i] = it->second;
    if (!added) continue;
    Vec3 u = to_index(positions + 3 * std::size_t(triangles[i]));
    const GridEdge e = decode_edge(vertex_edges[triangles[i]], grid.dims);
    for (int a = 0; a < 3; ++a) {
      if (a != e.axis && e.p[a] % grid.brick == 0) u[std::size_t(a)] = double(e.p[a]);  // on a brick face
      const double lo = box.origin[std::size_t(a)], hi = lo + box.range;
      fragment.positions.push_back(float(std::clamp(u[std::size_t(a)], lo, hi)));
    }
  }
  return encode_draco_in_box(fragment, grid.bits, box, path);
}

std::vector<std::size_t> zcurve_order(const std::vector<FragmentEntry>& fragments) {
  std::vector<std::pair<std::uint64_t, std::size_t>> coded(fragments.size());
  for (std::size_t i = 0; i < fragments.size(); ++i) coded[i] = {morton_code(fragments[i].coords), i};
  std::sort(coded.begin(), coded.end());
  std::vector<std::size_t> out(coded.size());
  for (std::size_t i = 0; i < coded.size(); ++i) out[i] = coded[i].second;
  return out;
}

std::string precomputed_manifest(const PrecomputedGrid& grid, const std::vector<FragmentEntry>& fragments) {
  for (std::size_t i = 1; i < fragments.size(); ++i)
    if (morton_code(fragments[i - 1].coords) >= morton_code(fragments[i].coords))
      throw Error(ErrorCode::Internal, "mesh fragments out of Z-curve order");
  std::string out;
  for (int a = 0; a < 3; ++a) put(out, float(grid.brick));  // chunk_shape
  for (int a = 0; a < 3; ++a) put(out, 0.0f);               // grid_origin
  put(out, std::uint32_t(1));                               // num_lods
  put(out, 1.0f);                                           // lod_scales
  for (int a = 0; a < 3; ++a) put(out, 0.0f);               // vertex_offsets
  put(out, std::uint32_t(fragments.size()));                // num_fragments_per_lod
  for (int a = 0; a < 3; ++a)
    for (const FragmentEntry& f : fragments) put(out, std::uint32_t(f.coords[std::size_t(a)]));
  for (const FragmentEntry& f : fragments) put(out, f.bytes);
  return out;
}

std::string precomputed_info(const PrecomputedGrid& grid) {
  // world = origin + direction * (spacing * index): row r is (D[r][c] * spacing[c], origin[r])
  nlohmann::json transform = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) transform.push_back(grid.direction[std::size_t(3 * r + c)] * grid.spacing[std::size_t(c)]);
    transform.push_back(grid.origin[std::size_t(r)]);
  }
  const nlohmann::json info = {{"@type", "neuroglancer_multilod_draco"},
                               {"vertex_quantization_bits", grid.bits},
                               {"transform", transform},
                               {"lod_scale_multiplier", 1.0},
                               {"segment_properties", "segment_properties"}};
  return info.dump(2) + "\n";
}

std::string prepare_precomputed_dir(const std::string& dir) {
  make_dir(without_trailing_slashes(dir));
  const std::string data = in_dir(dir, std::to_string(kPrecomputedSegment));
  { AtomicFile probe(data); }
  return data;
}

void write_precomputed_metadata(const std::string& dir, const PrecomputedGrid& grid,
                                const std::vector<FragmentEntry>& fragments, const std::string& label) {
  const std::string segment = std::to_string(kPrecomputedSegment);
  write_whole(in_dir(dir, segment + ".index"), precomputed_manifest(grid, fragments));
  const std::string properties = in_dir(dir, "segment_properties");
  make_dir(properties);
  const nlohmann::json props = {
      {"@type", "neuroglancer_segment_properties"},
      {"inline",
       {{"ids", {segment}}, {"properties", {{{"id", "label"}, {"type", "label"}, {"values", {label}}}}}}}};
  write_whole(in_dir(properties, "info"), props.dump(2) + "\n");
  write_whole(in_dir(dir, "info"), precomputed_info(grid));
}

PrecomputedManifest parse_precomputed_manifest(std::string_view bytes, const std::string& path) {
  PrecomputedManifest m;
  std::size_t at = 0;
  for (float& v : m.chunk_shape) v = take<float>(bytes, at, path);
  for (float& v : m.grid_origin) v = take<float>(bytes, at, path);
  if (take<std::uint32_t>(bytes, at, path) != 1)
    throw Error(ErrorCode::InvalidInput, path + ": a manifest of one level of detail was expected");
  m.lod_scale = take<float>(bytes, at, path);
  for (float& v : m.vertex_offset) v = take<float>(bytes, at, path);
  const std::uint32_t n = take<std::uint32_t>(bytes, at, path);
  if (bytes.size() != at + std::size_t(n) * 16)
    throw Error(ErrorCode::InvalidInput, path + ": the manifest's size does not match its " + std::to_string(n) +
                                             " fragments");
  m.fragments.resize(n);
  for (int a = 0; a < 3; ++a)
    for (FragmentEntry& f : m.fragments) f.coords[std::size_t(a)] = take<std::uint32_t>(bytes, at, path);
  for (FragmentEntry& f : m.fragments) f.bytes = take<std::uint32_t>(bytes, at, path);
  return m;
}

}  // namespace eg::io
