#include "mpi/mesh_output.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iterator>
#include <limits>
#include <new>

#include "io/atomic_file.h"
#include "io/mesh_formats.h"
#include "mpi/agreement.h"

namespace eg::mpi {
namespace {

// Messages and MPI-IO calls move at most this much at once (counts are ints).
constexpr std::size_t kChunkBytes = std::size_t(1) << 28;
// A rank's spooled records go to the file this much at a time (mpi/rank_spool.h).
constexpr std::size_t kCopyBytes = std::size_t(8) << 20;

std::string mpi_error_text(int err) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(err, text, &length);
  return std::string(text, std::size_t(length));
}

// Which fields every record has: what the single-process sink fixes from the first
// piece with vertices (normals) and the first with triangles (face groups). The ranks
// with vertices (triangles) agree on it, their options being the same.
io::RecordLayout job_layout(MPI_Comm comm, const RankSpool& spool) {
  const io::RecordLayout own = spool.layout();
  int mine[2] = {spool.any_vertices() && own.normals, spool.any_triangles() && own.face_groups};
  int any[2] = {0, 0};
  MPI_Allreduce(mine, any, 2, MPI_INT, MPI_LOR, comm);
  const io::RecordLayout job{any[0] != 0, any[1] != 0};
  if ((spool.any_vertices() && own.normals != job.normals) || (spool.any_triangles() && own.face_groups != job.face_groups))
    throw Error(ErrorCode::Internal, "the ranks' mesh records differ in their fields");
  return job;
}

template <class T>
void send_array(MPI_Comm comm, const Buffer<T>& a, int tag) {
  const std::uint64_t n = a.size();
  MPI_Send(&n, 1, MPI_UINT64_T, 0, tag, comm);
  const char* p = reinterpret_cast<const char*>(a.data());
  for (std::size_t done = 0, bytes = n * sizeof(T); done < bytes;) {
    const std::size_t k = std::min(kChunkBytes, bytes - done);
    MPI_Send(p + done, int(k), MPI_BYTE, 0, tag, comm);
    done += k;
  }
}

template <class T>
void recv_array(MPI_Comm comm, Buffer<T>& a, int from, int tag) {
  std::uint64_t n = 0;
  MPI_Recv(&n, 1, MPI_UINT64_T, from, tag, comm, MPI_STATUS_IGNORE);
  a.resize(std::size_t(n));
  char* p = reinterpret_cast<char*>(a.data());
  for (std::size_t done = 0, bytes = n * sizeof(T); done < bytes;) {
    const std::size_t k = std::min(kChunkBytes, bytes - done);
    MPI_Recv(p + done, int(k), MPI_BYTE, from, tag, comm, MPI_STATUS_IGNORE);
    done += k;
  }
}

// What a write at `at` of `size` bytes that returned `err` with `status` failed of ("" when
// it did not): MPI-IO may report a write cut short (a full disk, a file size limit) as a
// success with fewer bytes.
std::string write_failure(int err, const MPI_Status& status, std::size_t size) {
  if (err != MPI_SUCCESS) return "write: " + mpi_error_text(err);
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  if (count != int(size)) return "write: " + std::to_string(count) + " of " + std::to_string(size) + " bytes written";
  return {};
}

// Before a rank copies its spool into the job's file. A file size limit (ulimit -f) is an
// I/O error there, like a full disk, not a signal that kills the rank in the middle of
// the job. Tests make the copy fail half way (tests/test_mpi.cpp): a file size limit from
// here on (EG_MPI_TEST_FILE_SIZE_LIMIT), which MPI_Init's own files need not meet.
void limit_file_size_for_copy() {
  std::signal(SIGXFSZ, SIG_IGN);
  if (const char* limit = std::getenv("EG_MPI_TEST_FILE_SIZE_LIMIT")) {
    rlimit r{};
    getrlimit(RLIMIT_FSIZE, &r);
    r.rlim_cur = rlim_t(std::strtoull(limit, nullptr, 10));
    setrlimit(RLIMIT_FSIZE, &r);
  }
}

}  // namespace

OutputReservation::~OutputReservation() {
  if (owner_) ::unlink(temporary_.c_str());
}

void OutputReservation::reserve(const std::string& target) {
  target_ = target;
  { io::AtomicFile probe(target); }  // the directory exists and is writable, the target is no directory
  const std::size_t slash = target.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : target.substr(0, slash);
  const std::string base = slash == std::string::npos ? target : target.substr(slash + 1);
  temporary_ = (dir.empty() ? "" : dir) + "/." + base + ".tmp-mpi-" + std::to_string(::getpid());
  const int fd = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw Error(ErrorCode::IoError, "cannot write " + target + ": " + std::strerror(errno));
  ::close(fd);
  owner_ = true;
}

void OutputReservation::share(MPI_Comm comm, int rank) {
  std::uint64_t length = temporary_.size();
  MPI_Bcast(&length, 1, MPI_UINT64_T, 0, comm);
  temporary_.resize(length);
  MPI_Bcast(temporary_.data(), int(length), MPI_CHAR, 0, comm);
}

void OutputReservation::commit() {
  if (!owner_) return;
  if (std::rename(temporary_.c_str(), target_.c_str()) != 0)
    throw Error(ErrorCode::IoError, "cannot write " + target_ + ": " + std::strerror(errno));
  owner_ = false;
}

namespace {

// One part of the file that every rank has a share of, one share after another in rank
// order (PLY: the vertex records, then the face records; OBJ: the "v" lines, then the
// "f" lines; STL: the facets). `produce` hands this rank's share to its argument in
// order, in bounded chunks, on this thread (MPI is called from the main thread only).
struct Section {
  std::uint64_t bytes = 0;
  bool counted = true;  // false: `bytes` is found by a counting pass (OBJ's text)
  std::function<void(const io::WriteBytes&)> produce;
};

// The chunks a record formatter makes of the spool's pieces, formatted into one buffer
// each (write_items formats on worker threads) and handed on from this thread.
class Formatted {
 public:
  explicit Formatted(const io::WriteBytes& out) : out_(out) {}
  template <class Format>
  void operator()(Format&& format) {
    bytes_.clear();
    format([&](const char* data, std::size_t size) { bytes_.append(data, size); });
    out_(bytes_.data(), bytes_.size());
  }

 private:
  const io::WriteBytes& out_;
  std::string bytes_;
};

// This rank's sections of a `format` file.
std::vector<Section> spooled_sections(io::MeshFormat format, RankSpool& spool, io::RecordLayout layout) {
  const std::size_t face_chunk = kCopyBytes / io::ply_face_record_bytes(layout);
  std::vector<Section> sections;
  switch (format) {
    case io::MeshFormat::Ply:
      sections.push_back({spool.vertex_bytes(), true, [&spool](const io::WriteBytes& out) {
                            spool.copy_vertices(out, kCopyBytes);
                          }});
      sections.push_back({spool.triangles() * io::ply_face_record_bytes(layout), true,
                          [&spool, layout, face_chunk](const io::WriteBytes& out) {
                            Formatted emit(out);
                            spool.visit_triangles(
                                [&](const MeshPiece& p) {
                                  emit([&](const io::WriteBytes& w) { io::write_ply_faces(w, p, layout); });
                                },
                                layout.face_groups, face_chunk);
                          }});
      break;
    case io::MeshFormat::Obj:
      // Text: a line's length depends on its numbers, so the bytes are counted by
      // formatting them once before the offsets are known.
      sections.push_back({0, false, [&spool, layout](const io::WriteBytes& out) {
                            Formatted emit(out);
                            spool.visit_vertices(
                                [&](const MeshPiece& p) {
                                  emit([&](const io::WriteBytes& w) { io::write_obj_vertices(w, p, layout); });
                                },
                                kCopyBytes / 128);  // a "v" and a "vn" line take at most 107 bytes
                          }});
      sections.push_back({0, false, [&spool, layout](const io::WriteBytes& out) {
                            Formatted emit(out);
                            spool.visit_triangles(
                                [&](const MeshPiece& p) {
                                  emit([&](const io::WriteBytes& w) { io::write_obj_faces(w, p, layout); });
                                },
                                layout.face_groups, kCopyBytes / 72);  // an "f" line takes at most 71 bytes
                          }});
      break;
    case io::MeshFormat::Stl:
      sections.push_back({spool.triangles() * io::kStlFacetBytes, true, [&spool](const io::WriteBytes& out) {
                            Formatted emit(out);
                            spool.visit_facets(
                                [&](const MeshPiece& p) {
                                  emit([&](const io::WriteBytes& w) { io::write_stl_facets(w, p, p.positions); });
                                },
                                kCopyBytes / io::kStlFacetBytes);
                          }});
      break;
    default: throw Error(ErrorCode::Internal, "this format is not spooled");
  }
  return sections;
}

std::string spooled_header(io::MeshFormat format, const std::string& target, std::uint64_t total_vertices,
                           std::uint64_t total_triangles, io::RecordLayout layout) {
  switch (format) {
    case io::MeshFormat::Ply: return io::ply_header(total_vertices, total_triangles, layout);
    case io::MeshFormat::Obj: return std::string(io::kObjHeader);
    case io::MeshFormat::Stl: return io::stl_header(total_triangles, target);
    default: throw Error(ErrorCode::Internal, "this format is not spooled");
  }
}

}  // namespace

bool is_spooled(io::MeshFormat format) {
  return format == io::MeshFormat::Ply || format == io::MeshFormat::Obj || format == io::MeshFormat::Stl;
}

void write_spooled(MPI_Comm comm, const std::string& temporary, const std::string& target, io::MeshFormat format,
                   RankSpool& spool, std::uint64_t total_vertices, std::uint64_t total_triangles) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // The same on every rank (from the job's totals): it fails on all or none.
  (void)spooled_header(format, target, total_vertices, total_triangles, {});
  std::string failure;
  io::RecordLayout layout;
  try {
    layout = job_layout(comm, spool);
  } catch (const Error& e) {
    failure = e.what();  // every rank still makes the collective calls below
  }
  const std::string header = spooled_header(format, target, total_vertices, total_triangles, layout);
  const std::vector<Section> sections = spooled_sections(format, spool, layout);
  constexpr std::size_t kMostSections = 2;
  std::uint64_t mine[kMostSections] = {0, 0};
  for (std::size_t k = 0; k < sections.size(); ++k) {
    mine[k] = sections[k].bytes;
    if (sections[k].counted || !failure.empty()) continue;
    try {
      sections[k].produce([&](const char*, std::size_t size) { mine[k] += size; });
    } catch (const Error& e) {
      failure = e.what();
    }
  }
  // Where each rank's share of a section goes: after the header, the earlier sections
  // and the earlier ranks' shares of it.
  std::uint64_t before[kMostSections] = {0, 0}, total[kMostSections] = {0, 0};
  MPI_Exscan(mine, before, int(kMostSections), MPI_UINT64_T, MPI_SUM, comm);
  if (rank == 0) std::fill(std::begin(before), std::end(before), 0);  // MPI_Exscan leaves rank 0's undefined
  MPI_Allreduce(mine, total, int(kMostSections), MPI_UINT64_T, MPI_SUM, comm);
  MPI_Offset at[kMostSections] = {MPI_Offset(header.size() + before[0]),
                                  MPI_Offset(header.size() + total[0] + before[1])};

  limit_file_size_for_copy();
  auto check = [&](int err, const char* what) {
    if (err != MPI_SUCCESS && failure.empty()) failure = std::string(what) + ": " + mpi_error_text(err);
  };
  MPI_File file;
  const int opened = MPI_File_open(comm, temporary.c_str(), MPI_MODE_WRONLY, MPI_INFO_NULL, &file);
  // Opening is collective and fails on every rank or none (the same file for all).
  if (opened != MPI_SUCCESS) throw Error(ErrorCode::IoError, "cannot write " + temporary + ": " + mpi_error_text(opened));
  // Independent writes: each rank copies its records in chunks as it formats them.
  auto write_at = [&](MPI_Offset where, const char* data, std::size_t size) {
    if (!failure.empty()) return;
    MPI_Status status;
    failure = write_failure(MPI_File_write_at(file, where, data, int(size), MPI_BYTE, &status), status, size);
  };
  try {
    if (rank == 0) write_at(0, header.data(), header.size());
    for (std::size_t k = 0; k < sections.size() && failure.empty(); ++k) {
      std::uint64_t written = 0;
      sections[k].produce([&](const char* data, std::size_t size) {
        write_at(at[k] + MPI_Offset(written), data, size);
        written += size;
      });
      if (failure.empty() && written != mine[k])  // the offsets of every later share would be wrong
        throw Error(ErrorCode::Internal, "a rank wrote " + std::to_string(written) + " bytes of a section it counted " +
                                             std::to_string(mine[k]) + " bytes of");
    }
  } catch (const Error& e) {
    if (failure.empty()) failure = e.what();
  }
  check(MPI_File_sync(file), "sync");
  check(MPI_File_close(&file), "close");
  if (!failure.empty()) throw Error(ErrorCode::IoError, "cannot write " + temporary + ": " + failure);
}

void write_ply_streamed(MPI_Comm comm, const std::string& temporary, RankSpool& spool, std::uint64_t total_vertices,
                        std::uint64_t total_triangles) {
  write_spooled(comm, temporary, temporary, io::MeshFormat::Ply, spool, total_vertices, total_triangles);
}

namespace {

// A byte range of a spool and where it goes in the file.
struct SpoolRange {
  std::uint64_t from = 0, size = 0, at = 0;
};

// Collective: each rank copies its `ranges` of `spool` into the (reserved) file
// `temporary`, a chunk at a time. Throws as write_spooled.
void copy_spool_ranges(MPI_Comm comm, const std::string& temporary, const SpoolFile& spool,
                       const std::vector<SpoolRange>& ranges) {
  limit_file_size_for_copy();
  MPI_File file;
  const int opened = MPI_File_open(comm, temporary.c_str(), MPI_MODE_WRONLY, MPI_INFO_NULL, &file);
  // Opening is collective and fails on every rank or none (the same file for all).
  if (opened != MPI_SUCCESS) throw Error(ErrorCode::IoError, "cannot write " + temporary + ": " + mpi_error_text(opened));
  // Independent writes: each rank copies its spool a chunk at a time.
  std::string failure, chunk;
  try {
    for (const SpoolRange& r : ranges)
      for (std::uint64_t done = 0; done < r.size && failure.empty();) {
        chunk.resize(std::size_t(std::min<std::uint64_t>(kCopyBytes, r.size - done)));
        spool.read(r.from + done, chunk.data(), chunk.size());
        MPI_Status status;
        failure = write_failure(
            MPI_File_write_at(file, MPI_Offset(r.at + done), chunk.data(), int(chunk.size()), MPI_BYTE, &status), status,
            chunk.size());
        done += chunk.size();
      }
  } catch (const Error& e) {
    failure = e.what();
  }
  auto check = [&](int err, const char* what) {
    if (err != MPI_SUCCESS && failure.empty()) failure = std::string(what) + ": " + mpi_error_text(err);
  };
  check(MPI_File_sync(file), "sync");
  check(MPI_File_close(&file), "close");
  if (!failure.empty()) throw Error(ErrorCode::IoError, "cannot write " + temporary + ": " + failure);
}

std::vector<std::uint32_t> entry_words(const std::vector<io::FragmentEntry>& entries) {
  std::vector<std::uint32_t> words;  // x, y, z, bytes per fragment
  for (const io::FragmentEntry& f : entries)
    words.insert(words.end(), {std::uint32_t(f.coords[0]), std::uint32_t(f.coords[1]), std::uint32_t(f.coords[2]), f.bytes});
  return words;
}

std::vector<io::FragmentEntry> word_entries(const std::vector<std::uint32_t>& words) {
  std::vector<io::FragmentEntry> out;
  for (std::size_t i = 0; i + 3 < words.size(); i += 4) out.push_back({{words[i], words[i + 1], words[i + 2]}, words[i + 3]});
  return out;
}

}  // namespace

std::vector<io::FragmentEntry> write_fragments_collective(MPI_Comm comm, const std::string& temporary,
                                                          const SpoolFile& spool, const std::vector<io::FragmentEntry>& mine) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const std::vector<std::uint32_t> words = entry_words(mine);
  const int count = int(words.size());
  std::vector<int> counts(std::size_t(size), 0), offsets(std::size_t(size), 0);
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r) offsets[std::size_t(r)] = offsets[std::size_t(r - 1)] + counts[std::size_t(r - 1)];
  std::vector<std::uint32_t> all(std::size_t(offsets.back() + counts.back()));
  MPI_Allgatherv(words.data(), count, MPI_UINT32_T, all.data(), counts.data(), offsets.data(), MPI_UINT32_T, comm);
  const std::vector<io::FragmentEntry> entries = word_entries(all);
  // Each fragment's offset in the file, the fragments in the manifest's order.
  std::vector<std::uint64_t> at(entries.size(), 0);
  std::vector<io::FragmentEntry> ordered;
  std::uint64_t end = 0;
  for (const std::size_t i : io::zcurve_order(entries)) {
    at[i] = end;
    end += entries[i].bytes;
    ordered.push_back(entries[i]);
  }
  // This rank's fragments lie one after another in its spool, in `mine`'s order; runs of
  // them that are neighbours in the file too (all of them when the ranks' runs follow
  // the Z-curve) are copied as one range.
  const std::size_t first = std::size_t(offsets[std::size_t(rank)] / 4);
  std::vector<SpoolRange> ranges;
  std::uint64_t from = 0;
  for (std::size_t i = 0; i < mine.size(); ++i) {
    const std::uint64_t to = at[first + i];
    if (!ranges.empty() && ranges.back().at + ranges.back().size == to)
      ranges.back().size += mine[i].bytes;
    else
      ranges.push_back({from, mine[i].bytes, to});
    from += mine[i].bytes;
  }
  copy_spool_ranges(comm, temporary, spool, ranges);
  return ordered;
}

std::vector<RankPart> gather_parts(MPI_Comm comm, RankPart part) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  constexpr int kTag = 17002;
  std::vector<RankPart> parts;
  if (rank != 0) {
    const std::uint64_t firsts[2] = {part.first_vertex, part.first_triangle};
    MPI_Send(firsts, 2, MPI_UINT64_T, 0, kTag, comm);
    send_array(comm, part.positions, kTag);
    send_array(comm, part.normals, kTag);
    send_array(comm, part.triangles, kTag);
    send_array(comm, part.face_groups, kTag);
    return parts;
  }
  try {
    parts.resize(std::size_t(size));
    parts[0] = std::move(part);
    for (int r = 1; r < size; ++r) {
      RankPart& p = parts[std::size_t(r)];
      std::uint64_t firsts[2] = {0, 0};
      MPI_Recv(firsts, 2, MPI_UINT64_T, r, kTag, comm, MPI_STATUS_IGNORE);
      p.first_vertex = firsts[0], p.first_triangle = firsts[1];
      recv_array(comm, p.positions, r, kTag);
      recv_array(comm, p.normals, r, kTag);
      recv_array(comm, p.triangles, r, kTag);
      recv_array(comm, p.face_groups, r, kTag);
    }
  } catch (const std::bad_alloc&) {
    abort_job(comm, "out of memory gathering the mesh on rank 0");
  }
  return parts;
}

void write_gathered(const std::vector<RankPart>& parts, const std::string& path, const MeshWriteOptions& options) {
  const std::unique_ptr<MeshSink> sink = mesh_file_sink(path, options);
  for (const RankPart& p : parts) sink->append(p.piece());
  sink->finish();
}

}  // namespace eg::mpi
