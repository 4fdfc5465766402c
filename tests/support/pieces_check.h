// Reading a --pieces directory back as neuroglancer does (tests only; the test links
// Draco): the info JSON, the manifest, and every fragment decoded with the position
// dequantization skipped, checked as neuroglancer's decoder checks it, then placed with
// the manifest's formula and the info's transform. compare_pieces then matches the
// fragments' triangles against the single-file mesh of the same extraction.
#pragma once

#include <draco/compression/decode.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "io/precomputed_mesh.h"
#include "support/test_support.h"

namespace eg::test {

struct DecodedFragment {
  Dims coords{0, 0, 0};
  std::vector<std::array<double, 3>> world;     // vertex positions
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

// The fragments of `dir`, in the manifest's order. Fails the test (and returns what it
// has) on anything neuroglancer would refuse.
inline std::vector<DecodedFragment> read_pieces(const std::string& dir) {
  std::vector<DecodedFragment> out;
  const auto info = nlohmann::json::parse(read_file(dir + "/info"));
  EXPECT_EQ(info["@type"], "neuroglancer_multilod_draco");
  const int bits = info["vertex_quantization_bits"].get<int>();
  EXPECT_TRUE(bits == 10 || bits == 16);
  const std::vector<double> t = info["transform"].get<std::vector<double>>();
  EXPECT_EQ(t.size(), 12u);
  if (t.size() != 12) return out;
  const auto properties = nlohmann::json::parse(read_file(dir + "/segment_properties/info"));
  EXPECT_EQ(properties["inline"]["ids"][0], "1");

  const io::PrecomputedManifest m = io::parse_precomputed_manifest(read_file(dir + "/1.index"), dir + "/1.index");
  const std::string data = read_file(dir + "/1");
  std::size_t at = 0;
  for (std::size_t i = 0; i < m.fragments.size(); ++i) {
    const io::FragmentEntry& f = m.fragments[i];
    if (i > 0) EXPECT_LT(morton_code(m.fragments[i - 1].coords), morton_code(f.coords)) << "Z-curve order";
    EXPECT_GT(f.bytes, 0u);
    if (at + f.bytes > data.size()) {
      ADD_FAILURE() << "fragment " << i << " past the data file's end";
      return out;
    }
    draco::DecoderBuffer buffer;
    buffer.Init(data.data() + at, f.bytes);
    at += f.bytes;
    draco::Decoder decoder;
    decoder.SetSkipAttributeTransform(draco::GeometryAttribute::POSITION);  // as neuroglancer does
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) {
      ADD_FAILURE() << "fragment " << i << ": " << decoded.status().error_msg_string();
      return out;
    }
    const draco::Mesh& dm = *decoded.value();
    const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (!pos) {
      ADD_FAILURE() << "fragment " << i << " has no positions";
      return out;
    }
    // neuroglancer_draco.cc's checks
    EXPECT_EQ(pos->num_components(), 3);
    EXPECT_EQ(pos->data_type(), draco::DT_INT32);
    EXPECT_EQ(dm.GetAttributeElementType(pos->unique_id()), draco::MESH_CORNER_ATTRIBUTE);
    EXPECT_EQ(pos->size(), dm.num_points());

    DecodedFragment d;
    d.coords = f.coords;
    const double top = double((1u << bits) - 1);
    for (std::uint32_t p = 0; p < dm.num_points(); ++p) {
      std::int32_t q[3];
      pos->GetValue(pos->mapped_index(draco::PointIndex(p)), q);
      double stored[3];
      for (int a = 0; a < 3; ++a) {
        EXPECT_GE(q[a], 0);
        EXPECT_LE(double(q[a]), top);
        stored[a] = m.grid_origin[a] + m.vertex_offset[a] + m.chunk_shape[a] * (double(f.coords[std::size_t(a)]) + q[a] / top);
      }
      std::array<double, 3> w{};
      for (int r = 0; r < 3; ++r)
        w[std::size_t(r)] = t[std::size_t(4 * r)] * stored[0] + t[std::size_t(4 * r + 1)] * stored[1] +
                            t[std::size_t(4 * r + 2)] * stored[2] + t[std::size_t(4 * r + 3)];
      d.world.push_back(w);
    }
    for (std::uint32_t k = 0; k < dm.num_faces(); ++k) {
      const auto& face = dm.face(draco::FaceIndex(k));
      d.triangles.push_back({face[0].value(), face[1].value(), face[2].value()});
    }
    out.push_back(std::move(d));
  }
  EXPECT_EQ(at, data.size()) << "bytes after the last fragment";
  return out;
}

// `fragments` (in the manifest's Z-curve order) in brick index order (x fastest, then y,
// then z): the order of a default-mode mesh's bricks, which the streaming repair pass
// takes in slabs (accel/brick_order.h).
inline std::vector<DecodedFragment> in_slab_order(std::vector<DecodedFragment> fragments) {
  std::sort(fragments.begin(), fragments.end(), [](const DecodedFragment& a, const DecodedFragment& b) {
    return std::make_tuple(a.coords[2], a.coords[1], a.coords[0]) < std::make_tuple(b.coords[2], b.coords[1], b.coords[0]);
  });
  return fragments;
}

// The fragments cover `whole` (the single-file mesh of the same extraction, whose
// triangles come brick after brick in the same order): fragment after fragment, its
// triangles are the next ones of `whole`, each vertex within `tolerance` (world units)
// of the matching vertex, the winding kept; and the fragments meet without cracks: the
// copies of one vertex of `whole` in several fragments lie within `seam_tolerance` of
// each other. Returns the largest vertex distance.
inline double compare_pieces(const std::vector<DecodedFragment>& fragments, const Mesh& whole, double tolerance,
                             double seam_tolerance) {
  std::size_t next = 0;  // first triangle of `whole` not matched yet
  double worst = 0, widest_seam = 0;
  std::vector<std::array<double, 3>> first_copy(whole.vertex_count());
  std::vector<bool> seen(whole.vertex_count(), false);
  for (std::size_t i = 0; i < fragments.size(); ++i) {
    const DecodedFragment& f = fragments[i];
    const std::size_t n = f.triangles.size();
    if (next + n > whole.triangle_count()) {
      ADD_FAILURE() << "the fragments hold more triangles than the mesh";
      return worst;
    }
    // The mesh's triangles of this brick, each as its three corners.
    std::vector<std::array<std::array<double, 3>, 3>> ref(n);
    for (std::size_t k = 0; k < n; ++k)
      for (int c = 0; c < 3; ++c)
        for (int a = 0; a < 3; ++a)
          ref[k][std::size_t(c)][std::size_t(a)] = whole.positions[3 * std::size_t(whole.triangles[3 * (next + k) + std::size_t(c)]) + std::size_t(a)];
    std::vector<bool> used(n, false);
    auto distance = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
      return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    };
    std::size_t unmatched = 0;
    for (const auto& tri : f.triangles) {
      // The closest unused reference triangle under any rotation of the corners (the
      // winding must be kept: no reflections).
      double best = INFINITY;
      std::size_t best_k = n;
      int best_r = 0;
      for (std::size_t k = 0; k < n; ++k) {
        if (used[k]) continue;
        for (int r = 0; r < 3; ++r) {
          double d = 0;
          for (int c = 0; c < 3; ++c) d = std::max(d, distance(f.world[tri[std::size_t(c)]], ref[k][std::size_t((c + r) % 3)]));
          if (d < best) best = d, best_k = k, best_r = r;
        }
      }
      if (best_k == n || best > tolerance) {
        ++unmatched;
        continue;
      }
      used[best_k] = true;
      worst = std::max(worst, best);
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t v = whole.triangles[3 * (next + best_k) + std::size_t((c + best_r) % 3)];
        const std::array<double, 3>& p = f.world[tri[std::size_t(c)]];
        if (!seen[v]) seen[v] = true, first_copy[v] = p;
        widest_seam = std::max(widest_seam, distance(first_copy[v], p));
      }
    }
    EXPECT_EQ(unmatched, 0u) << "fragment " << i << " at " << f.coords[0] << " " << f.coords[1] << " " << f.coords[2];
    next += n;
  }
  EXPECT_EQ(next, whole.triangle_count()) << "triangles of the mesh in no fragment";
  EXPECT_LE(widest_seam, seam_tolerance) << "fragments give one vertex different positions";
  return worst;
}

}  // namespace eg::test
