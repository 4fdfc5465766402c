#include "engine/case_table.h"

#include <cstring>
#include <string>
#include <utility>

#include "edgegroups/edgegroups.h"
#include "engine/case_polygons.h"
#include "engine/edge_groups.h"

namespace eg {

namespace {
const char* const kClassicRows[256] = {
#include "engine/tables/classic_table.inc"
};
const char* const kEdgeGroupRows[256] = {
#include "engine/tables/edgegroup_table.inc"
};

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'b') return 10 + (c - 'a');
  return -1;
}

// Groups and polygons follow from the triangles.
void derive(CaseTable& table) {
  for (int c = 0; c < 256; ++c) {
    for (int t = 0; t < table.triangle_count[c]; ++t) {
      const auto& e = table.triangles[c];
      table.groups[c][t] = std::int8_t(edge_group(e[3 * t], e[3 * t + 1], e[3 * t + 2]));
    }
    const auto polygons = case_polygons(table, c);
    table.polygon_count[c] = std::uint8_t(polygons.size());
    for (std::size_t i = 0; i < polygons.size(); ++i) {
      CaseTable::Polygon& p = table.polygons[c][i];
      p.size = std::uint8_t(polygons[i].size);
      for (int k = 0; k < p.size; ++k) p.edges[k] = std::int8_t(polygons[i].edges[k]);
      const auto& all = polygon_triangulations(p.size);
      for (std::size_t k = 0; k < all.size(); ++k)
        if (is_legal(polygons[i], all[k])) p.legal |= std::uint64_t(1) << k;
    }
  }
}
}  // namespace

CaseTable parse_case_table(const char* const (&rows)[256]) {
  CaseTable table;
  for (int c = 0; c < 256; ++c) {
    const std::size_t n = std::strlen(rows[c]);
    if (n % 3 != 0 || n > 3 * CaseTable::kMaxTriangles)
      throw Error(ErrorCode::Internal, "case table row " + std::to_string(c) + " is malformed");
    table.triangle_count[c] = static_cast<std::uint8_t>(n / 3);
    table.triangles[c].fill(-1);
    table.groups[c].fill(-1);
    for (std::size_t i = 0; i < n; ++i) {
      const int e = hex_digit(rows[c][i]);
      if (e < 0) throw Error(ErrorCode::Internal, "case table row " + std::to_string(c) + " has a bad edge");
      table.triangles[c][i] = static_cast<std::int8_t>(e);
    }
  }
  derive(table);
  return table;
}

// With bit = below, Bourke's winding already faces -grad f (tested per case).
const CaseTable& classic_case_table() {
  static const CaseTable table = parse_case_table(kClassicRows);
  return table;
}

const CaseTable& edgegroup_case_table() {
  static const CaseTable table = parse_case_table(kEdgeGroupRows);
  return table;
}

const CaseTable& dynamic_case_table() {
  static const CaseTable table = [] {
    CaseTable t = classic_case_table();
    t.dynamic = true;
    return t;
  }();
  return table;
}

const CaseTable& case_table(Table kind) {
  switch (kind) {
    case Table::Classic: return classic_case_table();
    case Table::EdgeGroup: return edgegroup_case_table();
    case Table::Dynamic: return dynamic_case_table();
  }
  throw Error(ErrorCode::InvalidArgument, "unknown table");
}

}  // namespace eg
