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

PositionCache::PositionCache(const SpoolFile& file, std::uint64_t count, std::size_t block_vertices, std::size_t slots)
    : file_(file), count_(count), block_(block_vertices), tags_(slots, ~std::uint64_t(0)), slots_(slots) {}

const float* PositionCache::at(std::uint64_t index) {
  constexpr std::size_t kRecord = 3 * sizeof(float);
  const std::uint64_t block = index / block_;
  const std::size_t slot = std::size_t(block % tags_.size());
  Buffer<float>& p = slots_[slot];
  if (tags_[slot] != block) {
    const std::uint64_t first = block * block_;
    const std::size_t n = std::size_t(std::min<std::uint64_t>(block_, count_ - first));
    raw_.resize(n * kRecord);
    file_.read(first * kRecord, raw_.data(), raw_.size());
    bytes_read_ += raw_.size();
    if (p.empty()) held_bytes_ += block_ * kRecord;
    p.resize(3 * block_);
    for (std::size_t k = 0; k < 3 * n; ++k) {
      const std::uint32_t bits = io::get_le32(raw_.data() + 4 * k);
      std::memcpy(&p[k], &bits, sizeof bits);
    }
    tags_[slot] = block;
  }
  return p.data() + 3 * std::size_t(index - block * block_);
}

RankSpool::RankSpool(const std::string& prefix, const std::string& context, RankWeld& weld,
                     Buffer<std::uint64_t>& vertex_edges, Buffer<std::uint64_t>* triangle_cells, bool face_groups,
                     SpoolVertices kept)
    : weld_(weld), edges_(vertex_edges), tally_(context), context_(context), vertices_(prefix + ".vertices", context),
      faces_(prefix + ".faces", context), cells_(triangle_cells), face_groups_(face_groups), kept_(kept) {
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

  // The kept vertices, as the file has them (or their positions), and the triangles, in
  // local ids until the seam ids are known: a block at a time, so that a piece as large
  // as a rank's whole mesh (the default mode's, mpi/distributed_extract.h) takes no copy
  // of its size.
  const io::RecordLayout records = vertex_layout();
  for (std::size_t begin = 0; begin < piece.vertex_count; begin += kBlock) {
    const std::size_t end = std::min(piece.vertex_count, begin + kBlock);
    positions_.clear();
    normals_.clear();
    for (std::size_t v = begin; v < end; ++v) {
      if (!weld_.add(edges[v]) && kept_ == SpoolVertices::Owned) continue;
      positions_.insert(positions_.end(), piece.positions + 3 * v, piece.positions + 3 * v + 3);
      if (records.normals) normals_.insert(normals_.end(), piece.normals + 3 * v, piece.normals + 3 * v + 3);
    }
    MeshPiece kept;
    kept.vertex_count = positions_.size() / 3;
    kept.positions = positions_.data();
    kept.normals = records.normals ? normals_.data() : nullptr;
    io::write_vertex_records([&](const char* data, std::size_t size) { vertices_.append(data, size); }, kept, records);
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
  const io::RecordLayout layout = tally_.layout(), records = vertex_layout();
  const bool all = kept_ == SpoolVertices::All;
  // Where local vertex `local`'s record is among the kept ones.
  auto record_of = [&](std::size_t local) { return all ? std::uint64_t(local) : weld_.own_index(local); };
  constexpr std::uint32_t kNone = ~std::uint32_t(0);
  // The vertices the patched triangles' corners are (local ids), found with the vertices.
  std::unordered_map<std::uint64_t, std::uint32_t> corners;
  for (const auto& [cell, triangles] : patch.cells)
    for (const SpoolPatch::Triangle& t : triangles)
      for (std::uint64_t key : t.corners) corners.emplace(key, kNone);
  // Each block of records is read, patched in memory and written back once (when it
  // has a patched record): a busy pass patches many.
  const std::size_t vertex_record = io::vertex_record_bytes(records);
  Buffer<std::uint64_t> keys;
  std::string record, block;
  const std::uint64_t vertex_count = edge_keys_->size() / sizeof(std::uint64_t);
  for (std::uint64_t first = 0; first < vertex_count; first += kBlock) {
    keys.resize(std::size_t(std::min<std::uint64_t>(kBlock, vertex_count - first)));
    edge_keys_->read(first * sizeof(std::uint64_t), reinterpret_cast<char*>(keys.data()), keys.size() * sizeof(std::uint64_t));
    // The kept records of these vertices: [record_of(first), record_of(first + n)).
    const std::uint64_t kept_first = record_of(std::size_t(first));
    block.clear();
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const std::size_t local = std::size_t(first + i);
      if (const auto c = corners.find(keys[i]); c != corners.end()) c->second = std::uint32_t(local);
      const auto v = patch.vertices.find(keys[i]);
      if (v == patch.vertices.end() || !(all || weld_.owns(local))) continue;
      if (block.empty()) {
        block.resize(std::size_t(record_of(std::size_t(first + keys.size())) - kept_first) * vertex_record);
        vertices_.read(kept_first * vertex_record, block.data(), block.size());
      }
      MeshPiece one;
      one.vertex_count = 1;
      one.positions = v->second.position.data();
      one.normals = records.normals ? v->second.normal.data() : nullptr;
      record.clear();
      io::write_vertex_records([&](const char* data, std::size_t size) { record.append(data, size); }, one, records);
      record.copy(block.data() + std::size_t(record_of(local) - kept_first) * vertex_record, record.size());
    }
    if (!block.empty()) vertices_.write_at(kept_first * vertex_record, block.data(), block.size());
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

io::RecordLayout RankSpool::vertex_layout() const {
  if (kept_ == SpoolVertices::All) return {};
  io::RecordLayout records = tally_.layout();
  records.face_groups = false;
  return records;
}

void RankSpool::copy_vertices(const io::WriteBytes& write, std::size_t chunk) const {
  if (kept_ != SpoolVertices::Owned) throw Error(ErrorCode::Internal, context_ + ": this spool keeps no vertex records");
  std::string bytes;
  for (std::uint64_t at = 0; at < vertices_.size(); at += chunk) {
    bytes.resize(std::size_t(std::min<std::uint64_t>(chunk, vertices_.size() - at)));
    vertices_.read(at, bytes.data(), bytes.size());
    write(bytes.data(), bytes.size());
  }
}

void RankSpool::visit_vertices(const VisitPiece& visit, std::size_t most) const {
  if (kept_ != SpoolVertices::Owned) throw Error(ErrorCode::Internal, context_ + ": this spool keeps no vertex records");
  const io::RecordLayout records = vertex_layout();
  const std::size_t record = io::vertex_record_bytes(records);
  const std::uint64_t count = vertices_.size() / record;
  std::string raw;
  Buffer<float> positions, normals;
  for (std::uint64_t first = 0; first < count; first += most) {
    const std::size_t n = std::size_t(std::min<std::uint64_t>(most, count - first));
    raw.resize(n * record);
    vertices_.read(first * record, raw.data(), raw.size());
    positions.resize(3 * n);
    normals.resize(records.normals ? 3 * n : 0);
    for (std::size_t v = 0; v < n; ++v)
      for (std::size_t k = 0; k < (records.normals ? 6u : 3u); ++k) {
        const std::uint32_t bits = io::get_le32(raw.data() + v * record + 4 * k);
        std::memcpy(k < 3 ? &positions[3 * v + k] : &normals[3 * v + k - 3], &bits, sizeof bits);
      }
    MeshPiece piece;
    piece.vertex_count = n;
    piece.positions = positions.data();
    piece.normals = records.normals ? normals.data() : nullptr;
    visit(piece);
  }
}

void RankSpool::visit_local_triangles(std::size_t most, const LocalTriangles& visit) const {
  const bool groups = tally_.layout().face_groups;
  const std::size_t record = raw_face_bytes(groups);
  std::string raw;
  Buffer<std::uint32_t> local;
  Buffer<std::uint8_t> group;
  for (std::uint64_t first = 0; first < tally_.triangles(); first += most) {
    const std::size_t n = std::size_t(std::min<std::uint64_t>(most, tally_.triangles() - first));
    raw.resize(n * record);
    faces_.read(first * record, raw.data(), raw.size());
    local.resize(3 * n);
    group.resize(groups ? n : 0);
    for (std::size_t t = 0; t < n; ++t) {
      std::memcpy(local.data() + 3 * t, raw.data() + t * record, 3 * sizeof(std::uint32_t));
      if (groups) group[t] = std::uint8_t(raw[t * record + 3 * sizeof(std::uint32_t)]);
    }
    visit(n, local, groups ? group.data() : nullptr);
  }
}

void RankSpool::visit_triangles(const VisitPiece& visit, bool face_groups, std::size_t most) const {
  if (face_groups != tally_.layout().face_groups && tally_.triangles() > 0)
    throw Error(ErrorCode::Internal, context_ + ": this rank's triangles and the job's differ in face groups");
  visit_local_triangles(most, [&](std::size_t n, Buffer<std::uint32_t>& triangles, const std::uint8_t* groups) {
    for (std::uint32_t& v : triangles) v = std::uint32_t(weld_.global_id(v));
    MeshPiece piece;
    piece.triangle_count = n;
    piece.triangles = triangles.data();
    piece.face_groups = groups;
    visit(piece);
  });
}

void RankSpool::visit_facets(const VisitPiece& visit, std::size_t most) {
  if (kept_ != SpoolVertices::All) throw Error(ErrorCode::Internal, context_ + ": this spool keeps no positions");
  PositionCache cache(vertices_, vertices_.size() / (3 * sizeof(float)));
  Buffer<std::uint32_t> corners;
  Buffer<float> positions;
  visit_local_triangles(most, [&](std::size_t n, Buffer<std::uint32_t>& local, const std::uint8_t*) {
    positions.resize(9 * n);
    for (std::size_t c = 0; c < 3 * n; ++c) std::memcpy(&positions[3 * c], cache.at(local[c]), 3 * sizeof(float));
    for (std::size_t c = corners.size(); c < 3 * n; ++c) corners.push_back(std::uint32_t(c));
    MeshPiece piece;
    piece.vertex_count = 3 * n;
    piece.positions = positions.data();
    piece.triangle_count = n;
    piece.triangles = corners.data();
    visit(piece);
  });
  cache_held_bytes_ = cache.held_bytes();
  cache_bytes_read_ = cache.bytes_read();
}

}  // namespace eg::mpi
