#include "engine/extract_options.h"

#include <tbb/info.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/case_table.h"
#include "engine/tet_groups.h"

namespace eg {

// ---- names --------------------------------------------------------------------------
const char* table_name(Table table) noexcept {
  switch (table) {
    case Table::Classic: return "classic";
    case Table::EdgeGroup: return "edgegroup";
    case Table::Dynamic: return "dynamic";
  }
  return "?";
}

std::optional<Table> parse_table(std::string_view name) noexcept {
  for (Table t : {Table::Classic, Table::EdgeGroup, Table::Dynamic})
    if (name == table_name(t)) return t;
  return std::nullopt;
}

const char* macet_name(Macet macet) noexcept {
  switch (macet) {
    case Macet::None: return "none";
    case Macet::Projection: return "projection";
    case Macet::Transform: return "transform";
    case Macet::Warp: return "warp";
  }
  return "?";
}

std::optional<Macet> parse_macet(std::string_view name) noexcept {
  for (Macet m : {Macet::None, Macet::Projection, Macet::Transform, Macet::Warp})
    if (name == macet_name(m)) return m;
  return std::nullopt;
}

const char* cell_name(Cell cell) noexcept {
  switch (cell) {
    case Cell::Cube: return "cube";
    case Cell::Kuhn: return "kuhn";
    case Cell::Bcc: return "bcc";
  }
  return "?";
}

std::optional<Cell> parse_cell(std::string_view name) noexcept {
  for (Cell c : {Cell::Cube, Cell::Kuhn, Cell::Bcc})
    if (name == cell_name(c)) return c;
  return std::nullopt;
}

int edge_group_count(Cell cell) noexcept {
  return cell == Cell::Cube ? 8 : int(tet::edge_groups(cell).size());
}

// ---- presets --------------------------------------------------------------------------
ExtractOptions ExtractOptions::quality(double isovalue, Cell cell) {
  ExtractOptions o;
  o.isovalue = isovalue;
  o.cell = cell;
  if (cell != Cell::Cube) {  // the lattices have the displacement only
    o.macet = Macet::None;
    o.repair = false;
  }
  return o;
}

ExtractOptions ExtractOptions::plain(double isovalue, Cell cell) {
  ExtractOptions o = quality(isovalue, cell);
  o.table = Table::Classic;
  o.displace = 0.0;
  o.macet = Macet::None;
  o.repair = false;
  return o;
}

ExtractStats& ExtractStats::merge_guards(const ExtractStats& part) noexcept {
  vertices_moved += part.vertices_moved;
  moves_shortened += part.moves_shortened;
  flat_gradients += part.flat_gradients;
  max_displacement = std::max(max_displacement, part.max_displacement);
  return *this;
}

// ---- validation ------------------------------------------------------------------------
namespace {
int thread_limit() noexcept { return std::clamp(tbb::info::default_concurrency(), 1, kMaxThreads); }
}  // namespace

int resolved_threads(int requested) noexcept { return requested > 0 ? std::min(requested, thread_limit()) : thread_limit(); }

std::optional<std::string> threads_warning(int requested) {
  const int limit = thread_limit();
  if (requested <= limit) return std::nullopt;
  return "threads: " + std::to_string(requested) + " asked for, " + std::to_string(limit) + " used (" +
         (limit == kMaxThreads ? "the most an extraction takes" : "the hardware threads") + ")";
}

namespace {

void require(bool ok, ErrorCode code, const char* message) {
  if (!ok) throw Error(code, message);
}

}  // namespace

ExtractionPlan plan_extraction(const ExtractOptions& o) {
  using C = ErrorCode;
  require(std::isfinite(o.isovalue), C::InvalidArgument, "the isovalue must be a finite number");
  require(o.threads >= 0, C::InvalidArgument, "threads must be 0 (all) or positive");
  require(o.displace >= 0 && o.displace < 1, C::InvalidArgument, "the displacement gain must be in [0, 1)");
  require(o.macet_max_move > 0 && std::isfinite(o.macet_max_move), C::InvalidArgument,
          "the Macet move limit must be a positive number of cells");
  require(o.macet_strength > 0 && o.macet_strength <= 1, C::InvalidArgument, "the Macet strength must be in (0, 1]");
  require(o.macet_distance > 0 && o.macet_distance <= 1, C::InvalidArgument,
          "the Macet warp distance must be in (0, 1] cells");
  require(parse_cell(cell_name(o.cell)).has_value(), C::InvalidArgument, "unknown cell");
  if (o.repair) {
    require(o.repair_threshold > 0 && o.repair_threshold <= 1, C::InvalidArgument,
            "the repair threshold must be in (0, 1]");
    require(o.repair_passes >= 1, C::InvalidArgument, "the repair needs at least one pass");
  }
  if (o.cell != Cell::Cube) {
    require(o.macet == Macet::None, C::Unsupported,
            "Macet is implemented for cube cells only (use ExtractOptions::quality(iso, cell), or no Macet with kuhn "
            "or bcc)");
    require(!o.repair, C::Unsupported, "the repair pass works on cube cells only (use --cell cube or no repair)");
    require(!o.box, C::Unsupported, "a region of interest (box) works on cube cells only");
  }

  ExtractionPlan plan;
  plan.cell = o.cell;
  plan.threads = resolved_threads(o.threads);
  CutPolicy cut;
  cut.gain = o.displace;
  cut.macet = o.macet;
  cut.max_move = o.macet_max_move;
  cut.strength = o.macet_strength;
  cut.warp_distance = o.macet_distance;

  MarchingCubesParams& mc = plan.cubes;
  mc.isovalue = o.isovalue;
  mc.normals = o.normals;
  mc.face_groups = o.face_groups;
  mc.table = &case_table(o.table);
  mc.cut = cut;

  MarchingTetrahedraParams& mt = plan.tets;
  mt.cell = o.cell == Cell::Cube ? Cell::Kuhn : o.cell;
  mt.isovalue = o.isovalue;
  mt.normals = o.normals;
  mt.face_groups = o.face_groups;
  mt.cut = cut;

  plan.repair = o.repair;
  plan.repair_params.threshold = o.repair_threshold;
  plan.repair_params.passes = o.repair_passes;
  return plan;
}

BoxPlan plan_box(const ExtractOptions& o, const Dims& dims) {
  BoxPlan plan;
  for (int a = 0; a < 3; ++a) plan.hi[a] = dims[a] - 1;
  if (!o.box) return plan;
  const IndexBox& b = *o.box;
  static const char* const kAxis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (b.lo[a] < 0 || b.hi[a] > dims[a] || b.hi[a] - b.lo[a] < 2)
      throw Error(ErrorCode::InvalidArgument,
                  std::string("the box's ") + kAxis[a] + " range [" + std::to_string(b.lo[a]) + ", " +
                      std::to_string(b.hi[a]) + ") must hold at least two samples of the volume's 0.." +
                      std::to_string(dims[a]));
    const std::int64_t margin = o.repair ? ExtractOptions::kBoxRepairMargin : 0;
    plan.lo[a] = std::max<std::int64_t>(0, b.lo[a] - margin);
    plan.hi[a] = std::min<std::int64_t>(dims[a] - 1, b.hi[a] - 1 + margin);
    plan.crop_lo[a] = b.lo[a];
    plan.crop_hi[a] = b.hi[a] - 2;  // the last cell whose far corner is the box's last sample
    plan.crop = plan.crop || plan.lo[a] < b.lo[a] || plan.hi[a] > b.hi[a] - 1;
  }
  return plan;
}

}  // namespace eg
