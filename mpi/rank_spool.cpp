#include "mpi/rank_spool.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace eg::mpi {
namespace {

// Appends are buffered up to this much before a write(2).
constexpr std::size_t kSpoolBuffer = std::size_t(4) << 20;
// A piece's vertices and triangles are spooled this many at a time.
constexpr std::size_t kBlock = std::size_t(1) << 16;

// A triangle in the face spool: its three rank-local vertex ids (native order: the file
// is read back by the process that wrote it), then its face group when it has one.
std::size_t raw_face_bytes(bool groups) { return 3 * sizeof(std::uint32_t) + (groups ? 1 : 0); }

}  // namespace

SpoolFile::SpoolFile(const std::string& path, std::string context) : context_(std::move(context)) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd_ < 0) fail("cannot create the spool file " + path);
  if (::unlink(path.c_str()) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    errno = err;
    fail("cannot unlink the spool file " + path);
  }
}

SpoolFile::~SpoolFile() {
  if (fd_ >= 0) ::close(fd_);
}

void SpoolFile::fail(const std::string& what) const {
  throw Error(ErrorCode::IoError, context_ + ": " + what + ": " + std::strerror(errno));
}

void SpoolFile::append(const char* data, std::size_t size) {
  buffer_.append(data, size);
  size_ += size;
  if (buffer_.size() >= kSpoolBuffer) flush();
}

void SpoolFile::flush() {
  for (std::size_t done = 0; done < buffer_.size();) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("spool write");
    done += std::size_t(n);
  }
  buffer_.clear();
}

void SpoolFile::read(std::uint64_t at, char* out, std::size_t size) const {
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = ::pread(fd_, out + done, size - done, off_t(at + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;  // shorter than what was written
      fail("spool read");
    }
    done += std::size_t(n);
  }
}

void SpoolFile::write_at(std::uint64_t at, const char* data, std::size_t size) {
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = ::pwrite(fd_, data + done, size - done, off_t(at + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("spool write");
    done += std::size_t(n);
  }
}

RankSpool::RankSpool(const std::string& prefix, const std::string& context, RankWeld& weld,
                     Buffer<std::uint64_t>& vertex_edges, Buffer<std::uint64_t>* triangle_cells, bool face_groups)
    : weld_(weld), edges_(vertex_edges), tally_(context), context_(context), vertices_(prefix + ".vertices", context),
      faces_(prefix + ".faces", context), cells_(triangle_cells), face_groups_(face_groups) {
  if (cells_) {
    edge_keys_ = std::make_unique<SpoolFile>(prefix + ".edges", context);
    cell_keys_ = std::make_unique<SpoolFile>(prefix + ".cells", context);
  }
}

void RankSpool::append(const MeshPiece& given) {
  MeshPiece piece = given;
  if (!face_groups_) piece.face_groups = nullptr;
  const io::RecordLayout layout = tally_.check(piece);
  if (piece.values) throw Error(ErrorCode::Internal, context_ + ": a distributed extraction samples no values");
  if (edges_.size() < piece.vertex_count || (cells_ && cells_->size() < piece.triangle_count))
    throw Error(ErrorCode::Internal, context_ + ": a piece came without its vertices' grid edges or its triangles' cells");
  const std::uint64_t* edges = edges_.data() + (edges_.size() - piece.vertex_count);
  held_bytes_ = std::max(held_bytes_, piece.vertex_count * (3 * sizeof(float) * (layout.normals ? 2 : 1) + 8) +
                                          piece.triangle_count * (3 * sizeof(std::uint32_t) + 1 + (cells_ ? 8 : 0)));
  if (cells_) {  // the keys patch() finds records by
    edge_keys_->append(reinterpret_cast<const char*>(edges), piece.vertex_count * sizeof(std::uint64_t));
    cell_keys_->append(reinterpret_cast<const char*>(cells_->data() + (cells_->size() - piece.triangle_count)),
                       piece.triangle_count * sizeof(std::uint64_t));
    cells_->clear();
  }

  // The owned vertices, as the file has them, and the triangles, in local ids until the
  // seam ids are known: a block at a time, so that a piece as large as a rank's whole
  // mesh (the default mode's, mpi/distributed_extract.h) takes no copy of its size.
  for (std::size_t begin = 0; begin < piece.vertex_count; begin += kBlock) {
    const std::size_t end = std::min(piece.vertex_count, begin + kBlock);
    positions_.clear();
    normals_.clear();
    for (std::size_t v = begin; v < end; ++v) {
      if (!weld_.add(edges[v])) continue;
      positions_.insert(positions_.end(), piece.positions + 3 * v, piece.positions + 3 * v + 3);
      if (layout.normals) normals_.insert(normals_.end(), piece.normals + 3 * v, piece.normals + 3 * v + 3);
    }
    MeshPiece owned;
    owned.vertex_count = positions_.size() / 3;
    owned.positions = positions_.data();
    owned.normals = layout.normals ? normals_.data() : nullptr;
    io::write_vertex_records([&](const char* data, std::size_t size) { vertices_.append(data, size); }, owned, layout);
  }
  edges_.clear();
  const std::size_t record = raw_face_bytes(layout.face_groups);
  for (std::size_t begin = 0; begin < piece.triangle_count; begin += kBlock) {
    const std::size_t end = std::min(piece.triangle_count, begin + kBlock);
    raw_.resize((end - begin) * record);
    for (std::size_t t = begin; t < end; ++t) {
      char* out = raw_.data() + (t - begin) * record;
      std::memcpy(out, piece.triangles + 3 * t, 3 * sizeof(std::uint32_t));
      if (layout.face_groups) out[3 * sizeof(std::uint32_t)] = char(piece.face_groups[t]);
    }
    faces_.append(raw_.data(), raw_.size());
  }
}

void RankSpool::finish() {
  tally_.finish();
  vertices_.flush();
  faces_.flush();
  if (cells_) {
    edge_keys_->flush();
    cell_keys_->flush();
  }
  positions_ = {};
  normals_ = {};
  raw_ = std::string();
}

void RankSpool::patch(const SpoolPatch& patch) {
  if (patch.empty()) return;
  if (!cells_) throw Error(ErrorCode::Internal, context_ + ": patching a spool without its keys");
  const io::RecordLayout layout = tally_.layout();
  constexpr std::uint32_t kNone = ~std::uint32_t(0);
  // The vertices the patched triangles' corners are (local ids), found with the vertices.
  std::unordered_map<std::uint64_t, std::uint32_t> corners;
  for (const auto& [cell, triangles] : patch.cells)
    for (const SpoolPatch::Triangle& t : triangles)
      for (std::uint64_t key : t.corners) corners.emplace(key, kNone);
  // Each block of records is read, patched in memory and written back once (when it
  // has a patched record): a busy pass patches many.
  const std::size_t vertex_record = io::vertex_record_bytes(layout);
  Buffer<std::uint64_t> keys;
  std::string record, block;
  const std::uint64_t vertex_count = edge_keys_->size() / sizeof(std::uint64_t);
  for (std::uint64_t first = 0; first < vertex_count; first += kBlock) {
    keys.resize(std::size_t(std::min<std::uint64_t>(kBlock, vertex_count - first)));
    edge_keys_->read(first * sizeof(std::uint64_t), reinterpret_cast<char*>(keys.data()), keys.size() * sizeof(std::uint64_t));
    // The owned records of these vertices: [own_index(first), own_index(first + n)).
    const std::uint64_t own_first = weld_.own_index(std::size_t(first));
    block.clear();
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const std::size_t local = std::size_t(first + i);
      if (const auto c = corners.find(keys[i]); c != corners.end()) c->second = std::uint32_t(local);
      const auto v = patch.vertices.find(keys[i]);
      if (v == patch.vertices.end() || !weld_.owns(local)) continue;
      if (block.empty()) {
        block.resize(std::size_t(weld_.own_index(std::size_t(first + keys.size())) - own_first) * vertex_record);
        vertices_.read(own_first * vertex_record, block.data(), block.size());
      }
      MeshPiece one;
      one.vertex_count = 1;
      one.positions = v->second.position.data();
      one.normals = layout.normals ? v->second.normal.data() : nullptr;
      record.clear();
      io::write_vertex_records([&](const char* data, std::size_t size) { record.append(data, size); }, one, layout);
      record.copy(block.data() + std::size_t(weld_.own_index(local) - own_first) * vertex_record, record.size());
    }
    if (!block.empty()) vertices_.write_at(own_first * vertex_record, block.data(), block.size());
  }
  // A patched cell's k-th triangle here is its k-th in the patch.
  std::unordered_map<std::uint64_t, std::size_t> seen;
  const std::size_t face_record = raw_face_bytes(layout.face_groups);
  for (std::uint64_t first = 0; first < tally_.triangles(); first += kBlock) {
    keys.resize(std::size_t(std::min<std::uint64_t>(kBlock, tally_.triangles() - first)));
    cell_keys_->read(first * sizeof(std::uint64_t), reinterpret_cast<char*>(keys.data()), keys.size() * sizeof(std::uint64_t));
    block.clear();
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const auto cell = patch.cells.find(keys[i]);
      if (cell == patch.cells.end()) continue;
      const std::size_t k = seen[keys[i]]++;
      if (k >= cell->second.size())
        throw Error(ErrorCode::Internal, context_ + ": a repaired cell has more triangles here than the pass gave it");
      if (block.empty()) {
        block.resize(keys.size() * face_record);
        faces_.read(first * face_record, block.data(), block.size());
      }
      const SpoolPatch::Triangle& t = cell->second[k];
      char* out = block.data() + i * face_record;
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t v = corners.at(t.corners[std::size_t(c)]);
        if (v == kNone) throw Error(ErrorCode::Internal, context_ + ": a repaired triangle's corner has no vertex here");
        std::memcpy(out + c * sizeof(std::uint32_t), &v, sizeof v);
      }
      if (layout.face_groups) out[3 * sizeof(std::uint32_t)] = char(t.group);
    }
    if (!block.empty()) faces_.write_at(first * face_record, block.data(), block.size());
  }
  for (const auto& [id, count] : seen)
    if (count != patch.cells.at(id).size())
      throw Error(ErrorCode::Internal, context_ + ": a repaired cell has fewer triangles here than the pass gave it");
}

void RankSpool::copy_vertices(const WriteAt& write, std::size_t chunk) const {
  std::string bytes;
  for (std::uint64_t at = 0; at < vertices_.size(); at += chunk) {
    bytes.resize(std::size_t(std::min<std::uint64_t>(chunk, vertices_.size() - at)));
    vertices_.read(at, bytes.data(), bytes.size());
    write(at, bytes.data(), bytes.size());
  }
}

void RankSpool::copy_faces(const WriteAt& write, io::RecordLayout layout, std::size_t chunk) const {
  if (tally_.triangles() == 0) return;
  if (layout.face_groups != tally_.layout().face_groups)
    throw Error(ErrorCode::Internal, context_ + ": this rank's triangles and the job's differ in face groups");
  const std::size_t record = raw_face_bytes(layout.face_groups);
  const std::size_t per_chunk = std::max<std::size_t>(1, chunk / io::ply_face_record_bytes(layout));
  std::string raw, bytes;
  Buffer<std::uint32_t> triangles;
  Buffer<std::uint8_t> groups;
  std::uint64_t written = 0;
  for (std::uint64_t first = 0; first < tally_.triangles(); first += per_chunk) {
    const std::size_t n = std::size_t(std::min<std::uint64_t>(per_chunk, tally_.triangles() - first));
    raw.resize(n * record);
    faces_.read(first * record, raw.data(), raw.size());
    triangles.resize(3 * n);
    groups.resize(layout.face_groups ? n : 0);
    for (std::size_t t = 0; t < n; ++t) {
      std::uint32_t local[3];
      std::memcpy(local, raw.data() + t * record, sizeof local);
      for (int k = 0; k < 3; ++k) triangles[3 * t + std::size_t(k)] = std::uint32_t(weld_.global_id(local[k]));
      if (layout.face_groups) groups[t] = std::uint8_t(raw[t * record + sizeof local]);
    }
    MeshPiece piece;
    piece.triangle_count = n;
    piece.triangles = triangles.data();
    piece.face_groups = layout.face_groups ? groups.data() : nullptr;
    bytes.clear();
    io::write_ply_faces([&](const char* data, std::size_t size) { bytes.append(data, size); }, piece, layout);
    write(written, bytes.data(), bytes.size());
    written += bytes.size();
  }
}

}  // namespace eg::mpi
