// place_edge_batch: place_edges and move_distances (engine/vertex_placement.h), and
// place_point_batch: place_points (engine/point_batch.h), each compiled twice, for AVX2
// and for baseline x86-64, the copy chosen once at load time by the CPU (GCC's
// target_clones: an ifunc; one clone per listed target). The batch loops are
// written for the compiler to vectorize, and AVX2 runs them twice as wide. Both copies
// give the same bits: they use only +, -, *, /, sqrt and selects, which IEEE 754 rounds
// the same at any width, and the engine is compiled without contraction into fused
// multiply-adds (-ffp-contract=off; the AVX2 clone has no FMA either).
// tests/test_place_edge_batch.cpp checks the bits against the baseline loops; it fails
// when the clone is built with FMA contraction.
#include "engine/point_batch.h"
#include "engine/vertex_placement.h"

namespace eg {

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define EG_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define EG_CLONES
#endif

EG_CLONES void place_edge_batch(EdgeBatch<float>& b, float iso, const PlacementRule<float>& rule, bool want_normal,
                                bool moves) {
  place_edges(b, iso, rule, want_normal);
  if (moves) move_distances(b);
}

EG_CLONES void place_edge_batch(EdgeBatch<double>& b, double iso, const PlacementRule<double>& rule, bool want_normal,
                                bool moves) {
  place_edges(b, iso, rule, want_normal);
  if (moves) move_distances(b);
}

EG_CLONES void place_point_batch(PointBatch<float>& b, const float (&spacing)[3], bool warp,
                                 const WarpConstants<float>& c) {
  place_points(b, spacing, warp, c);
}

EG_CLONES void place_point_batch(PointBatch<double>& b, const double (&spacing)[3], bool warp,
                                 const WarpConstants<double>& c) {
  place_points(b, spacing, warp, c);
}

}  // namespace eg
