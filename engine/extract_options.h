// One home for the extraction options (eg::ExtractOptions, edgegroups.h): their names,
// the presets, and the validation that turns them into kernel parameters. Every entry
// point (eg::extract, the brick pipeline, the CLI, the bench, Python) goes through
// plan_extraction, so the kernels and the repair pass take their parameters as valid.
#pragma once

#include <optional>
#include <string>

#include "edgegroups/edgegroups.h"
#include "engine/marching_cubes.h"
#include "engine/marching_tetrahedra.h"
#include "engine/repair.h"

namespace eg {

// More threads than this are taken as this many: a CPU-bound kernel gains nothing from
// them, and every arena slot costs memory.
inline constexpr int kMaxThreads = 256;

// The arena size for ExtractOptions::threads: 0 means every hardware thread; more than
// the hardware threads (oneTBB's default concurrency, which honours the process's CPU
// affinity) or kMaxThreads are taken as the smaller of the two. oneTBB would start no
// more workers than that anyway, and warns on stderr when an arena asks for them.
int resolved_threads(int requested) noexcept;

// The one-line warning when resolved_threads(requested) is not what was asked for
// ("threads: 1000000 asked for, 2 used (the hardware threads)"), else nullopt.
std::optional<std::string> threads_warning(int requested);

// What validated options ask of the kernels.
struct ExtractionPlan {
  Cell cell = Cell::Cube;
  MarchingCubesParams cubes;      // cell == Cube
  MarchingTetrahedraParams tets;  // cell == Kuhn or Bcc
  bool repair = false;
  RepairParams repair_params;
  int threads = 1;  // resolved and clamped
};

// Throws Error(InvalidArgument) naming the first bad option (a non-finite isovalue, a
// gain outside [0, 1), ...) and Error(Unsupported) for Macet or the repair pass on
// tetrahedral cells, or a box on them.
ExtractionPlan plan_extraction(const ExtractOptions& options);

// What a region of interest (ExtractOptions::box) asks of a volume of `dims` samples:
// the samples whose cells are extracted (the box, grown by kBoxRepairMargin cells with
// the repair pass, clipped to the volume) and, when that is larger than the box, the
// cells the mesh is cropped to afterwards (engine/mesh_crop.h). Without a box: the
// whole volume, no crop.
struct BoxPlan {
  Dims lo{0, 0, 0}, hi{0, 0, 0};  // inclusive sample range to extract
  bool crop = false;
  Dims crop_lo{0, 0, 0}, crop_hi{0, 0, 0};  // inclusive range of cells (their corner 0) to keep
};
// Throws Error(InvalidArgument) when the box is not inside the volume or holds fewer
// than two samples along an axis.
BoxPlan plan_box(const ExtractOptions& options, const Dims& dims);

}  // namespace eg
