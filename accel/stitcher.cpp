#include "accel/stitcher.h"

#include "engine/lattice_bricks.h"

#include <limits>

namespace eg {

namespace {

// How many bricks contain each grid edge of a brick's mesh (1, 2 or 4: two per axis
// across which the edge lies on a seam, BrickGrid::on_seam), for keys in the kernel's
// order, row by row: the last key's row is kept, so a key of the same row decodes with a
// subtraction instead of three 64-bit divisions (`perf`: the per-vertex decode was half
// of the stitcher, which runs in the pipeline's serial stage).
class GridEdgeSharers {
 public:
  explicit GridEdgeSharers(const BrickGrid& g) : grid_(g), X_(std::uint64_t(g.dims()[0])) {}

  std::uint32_t operator()(std::uint64_t key) {
    const std::uint64_t index = key / 3;
    const int axis = int(key % 3);
    if (index - row_ >= X_) start_row(index);  // another row (unsigned: also below it)
    std::uint32_t n = 1;
    if (axis != 0) n <<= std::uint32_t(grid_.on_seam(std::int64_t(index - row_), 0));
    if (axis != 1) n <<= std::uint32_t(seam_y_);
    if (axis != 2) n <<= std::uint32_t(seam_z_);
    return n;
  }

 private:
  void start_row(std::uint64_t index) {
    row_ = index - index % X_;
    const std::uint64_t yz = index / X_, Y = std::uint64_t(grid_.dims()[1]);
    seam_y_ = grid_.on_seam(std::int64_t(yz % Y), 1), seam_z_ = grid_.on_seam(std::int64_t(yz / Y), 2);
  }

  const BrickGrid& grid_;
  std::uint64_t X_;
  std::uint64_t row_ = ~std::uint64_t(0) / 2;  // linear index of the current row's x = 0
  bool seam_y_ = false, seam_z_ = false;
};

}  // namespace

std::uint32_t Stitcher::lattice_sharers(std::uint64_t key) const {
  std::int64_t bricks[kMaxLatticeEdgeBricks];
  return std::uint32_t(lattice_edge_bricks(grid_, *lattice_, key, bricks));
}

void Stitcher::add(std::int64_t brick, const Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
                   Buffer<std::uint64_t>* new_vertex_edges) {
  const std::uint64_t code = order_ == BrickOrder::Morton ? morton_code(grid_.coords(brick)) : std::uint64_t(brick);
  if (stitched_any_ && code <= last_code_) throw Error(ErrorCode::Internal, "bricks reached the stitcher out of order");
  stitched_any_ = true;
  last_code_ = code;
  const std::size_t n = mesh.vertex_count();
  const bool with_normals = !mesh.normals.empty();
  global_.resize(n);
  // At most n new vertices: sized once (no initialisation), trimmed after.
  const bool with_values = !mesh.values.empty();
  positions_.resize(3 * n);
  normals_.resize(with_normals ? 3 * n : 0);
  values_.resize(with_values ? n : 0);
  std::size_t fresh = 0;
  const std::uint64_t first = next_id_;
  opened_.clear();
  closed_.clear();
  GridEdgeSharers grid_sharers(grid_);
  for (std::size_t v = 0; v < n; ++v) {
    const std::uint64_t key = vertex_edges[v];
    const std::uint32_t shared = lattice_ ? lattice_sharers(key) : grid_sharers(key);
    if (shared > 1) {
      const auto it = seams_.find(key);
      if (it != seams_.end()) {  // an earlier brick has it
        global_[v] = it->second.id;
        if (--it->second.sharers_left == 0) {
          closed_.push_back(it->second.id);
          seams_.erase(it);
        }
        continue;
      }
    }
    if (next_id_ >= std::numeric_limits<std::uint32_t>::max())
      throw Error(ErrorCode::Unsupported, "the mesh would have more than 2^32 - 1 vertices");
    global_[v] = std::uint32_t(next_id_++);
    // A later brick sharing the edge looks it up. (When a brick drops a vertex that only
    // NaN cells use, a sharer may never come: the entry then stays, which costs memory
    // only.)
    if (shared > 1) {
      seams_.emplace(key, SeamVertex{global_[v], shared - 1});
      opened_.push_back(global_[v]);
    }
    if (new_vertex_edges) new_vertex_edges->push_back(key);
    for (int a = 0; a < 3; ++a) positions_[3 * fresh + std::size_t(a)] = mesh.positions[3 * v + std::size_t(a)];
    if (with_normals)
      for (int a = 0; a < 3; ++a) normals_[3 * fresh + std::size_t(a)] = mesh.normals[3 * v + std::size_t(a)];
    if (with_values) values_[fresh] = mesh.values[v];
    ++fresh;
  }
  positions_.resize(3 * fresh);
  if (with_normals) normals_.resize(3 * fresh);
  if (with_values) values_.resize(fresh);
  triangles_out_.resize(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) triangles_out_[i] = global_[mesh.triangles[i]];
  MeshPiece piece;
  piece.first_vertex = first;
  piece.vertex_count = std::size_t(next_id_ - first);
  piece.positions = positions_.data();
  piece.normals = with_normals ? normals_.data() : nullptr;
  piece.values = with_values ? values_.data() : nullptr;
  piece.triangle_count = mesh.triangle_count();
  piece.triangles = triangles_out_.data();
  piece.face_groups = face_groups_ && !mesh.face_groups.empty() ? mesh.face_groups.data() : nullptr;
  triangles_ += piece.triangle_count;
  sink_.append(piece);
  if (topology_) topology_->add_piece(piece, opened_, closed_);
}

}  // namespace eg
