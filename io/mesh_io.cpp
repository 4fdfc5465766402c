// eg::write_mesh / eg::read_mesh: validation, dispatch by extension, whole-file reading,
// and the buffered parallel writer the formats share.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <memory>
#include <mutex>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include "edgegroups/edgegroups.h"
#include "io/mesh_formats.h"
#include "engine/mesh_check.h"
#include "engine/progress.h"
#include "io/volume_error.h"

namespace eg {

namespace io {

void throw_invalid(const std::string& path, const std::string& problem) {
  throw Error(ErrorCode::InvalidInput, path + ": " + problem);
}

namespace {
thread_local WriteProgress* current_write_progress = nullptr;
thread_local ProgressReporter* current_write_reporter = nullptr;
}  // namespace

WriteProgress::WriteProgress(const ProgressCallback& callback, double total)
    : reporter_(callback ? std::make_unique<ProgressReporter>(callback, total) : nullptr),
      previous_(current_write_progress) {
  current_write_progress = this;
  current_write_reporter = reporter_.get();
}

WriteProgress::~WriteProgress() {
  current_write_progress = previous_;
  current_write_reporter = previous_ ? previous_->reporter_.get() : nullptr;
}

void WriteProgress::check() const {
  if (reporter_) reporter_->check();
}

void WriteProgress::finish() {
  if (reporter_) reporter_->finish();
}

RecordLayout layout_of(const Mesh& mesh) {
  return {!mesh.normals.empty(), !mesh.face_groups.empty() && mesh.face_groups.size() == mesh.triangle_count(),
          !mesh.values.empty() && mesh.values.size() == mesh.vertex_count()};
}

void write_items(const WriteBytes& write, std::size_t count, std::size_t max_item_bytes, const FormatItems& format) {
  if (count == 0) return;
  // 4 MB blocks: large enough that each write() streams at disk speed, small enough that
  // a few in flight per thread stay cheap.
  constexpr std::size_t kBlockBytes = std::size_t{4} << 20;
  const std::size_t per_block = std::max<std::size_t>(1, kBlockBytes / max_item_bytes);
  ProgressReporter* const progress = current_write_reporter;  // write_mesh's, if any
  struct Block {
    std::size_t begin = 0, end = 0, size = 0;
    Buffer<char> bytes;
  };
  // Blocks are recycled, so the buffers are paged in once rather than once per block.
  // `owned` keeps them alive (and frees them if a write throws); `free` lists idle ones.
  std::mutex pool_mutex;
  std::vector<std::unique_ptr<Block>> owned;
  std::vector<Block*> free;
  std::size_t next = 0;

  auto take_block = [&](tbb::flow_control& fc) -> Block* {
    if (next >= count || (progress && progress->cancelled())) {
      fc.stop();
      return nullptr;
    }
    std::lock_guard<std::mutex> lock(pool_mutex);
    if (free.empty()) {
      owned.push_back(std::make_unique<Block>());
      free.push_back(owned.back().get());
    }
    Block* b = free.back();
    free.pop_back();
    b->begin = next;
    b->end = next = std::min(count, next + per_block);
    return b;
  };
  auto format_block = [&](Block* b) {
    b->bytes.resize((b->end - b->begin) * max_item_bytes);
    b->size = static_cast<std::size_t>(format(b->begin, b->end, b->bytes.data()) - b->bytes.data());
    return b;
  };
  auto write_block = [&](Block* b) {
    write(b->bytes.data(), b->size);
    if (progress) progress->advance(double(b->end - b->begin));
    std::lock_guard<std::mutex> lock(pool_mutex);
    free.push_back(b);
  };
  const auto tokens = static_cast<std::size_t>(2 * tbb::this_task_arena::max_concurrency());
  tbb::parallel_pipeline(tokens,
                         tbb::make_filter<void, Block*>(tbb::filter_mode::serial_in_order, take_block) &
                             tbb::make_filter<Block*, Block*>(tbb::filter_mode::parallel, format_block) &
                             tbb::make_filter<Block*, void>(tbb::filter_mode::serial_in_order, write_block));
  if (progress) progress->check();
}

MeshFormat mesh_format_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    throw Error(ErrorCode::InvalidArgument,
                "mesh file " + path + " has no extension (use .ply, .obj, .stl, .drc or .glb)");
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".ply") return MeshFormat::Ply;
  if (ext == ".obj") return MeshFormat::Obj;
  if (ext == ".stl") return MeshFormat::Stl;
  if (ext == ".drc") return MeshFormat::Drc;
  if (ext == ".glb") return MeshFormat::Glb;
  throw Error(ErrorCode::InvalidArgument,
              "unknown mesh format '" + path.substr(dot) + "' of " + path + " (use .ply, .obj, .stl, .drc or .glb)");
}

MeshFormatInfo format_info(MeshFormat format, const MeshWriteOptions& options) {
  switch (format) {
    case MeshFormat::Ply: return {"PLY", true, true, true};
    case MeshFormat::Obj: return {"OBJ", true, false, false};
    case MeshFormat::Stl: return {"STL", false, false, false};
    case MeshFormat::Drc: return {"Draco", true, true, true};
    case MeshFormat::Glb: return {options.draco ? "glTF with Draco" : "glTF", true, true, !options.draco};
  }
  return {};
}

}  // namespace io

MeshPiece whole_piece(const Mesh& mesh) noexcept {
  const io::RecordLayout layout = io::layout_of(mesh);
  MeshPiece piece;
  piece.vertex_count = mesh.vertex_count();
  piece.positions = mesh.positions.data();
  piece.normals = layout.normals ? mesh.normals.data() : nullptr;
  piece.triangle_count = mesh.triangle_count();
  piece.triangles = mesh.triangles.data();
  piece.face_groups = layout.face_groups ? mesh.face_groups.data() : nullptr;
  piece.values = layout.values ? mesh.values.data() : nullptr;
  return piece;
}

namespace {

// A whole file in memory. Regular files are mapped: no copy and, above all, no fresh
// pages to fault in (first-touching a big buffer costs more than parsing it). Pipes and
// devices are read into a buffer.
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) : path_(path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) fail(errno);
    struct Closer {
      int fd;
      ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st;
    if (::fstat(fd, &st) != 0) fail(errno);
    if (S_ISDIR(st.st_mode)) fail(EISDIR);
    if (S_ISREG(st.st_mode)) {
      size_ = static_cast<std::size_t>(st.st_size);
      if (size_ == 0) return;
      map_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (map_ != MAP_FAILED) return;
      map_ = nullptr;
    }
    read_all(fd);
  }
  ~FileBytes() {
    if (map_) ::munmap(map_, size_);
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  std::string_view bytes() const {
    return map_ ? std::string_view(static_cast<const char*>(map_), size_) : std::string_view(buffer_.data(), size_);
  }

 private:
  void read_all(int fd) {
    size_ = 0;
    for (;;) {
      if (size_ == buffer_.size()) buffer_.resize(std::max<std::size_t>(2 * buffer_.size(), 1 << 16));
      const ssize_t n = ::read(fd, buffer_.data() + size_, buffer_.size() - size_);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(errno);
      if (n == 0) return;
      size_ += static_cast<std::size_t>(n);
    }
  }
  [[noreturn]] void fail(int err) const {
    const char* why = err == ENOENT ? "no such file" : err == EACCES ? "permission denied"
                    : err == EISDIR ? "is a directory" : std::strerror(err);
    throw Error(ErrorCode::IoError, "cannot read " + path_ + ": " + why);
  }

  std::string path_;
  void* map_ = nullptr;
  std::size_t size_ = 0;
  Buffer<char> buffer_;
};

}  // namespace

MeshFormatInfo mesh_format_carries(const std::string& path, const MeshWriteOptions& options) {
  return io::format_info(io::mesh_format_of(path), options);
}

void write_mesh(const std::string& path, const Mesh& mesh, const MeshWriteOptions& options) {
  const io::MeshFormat format = io::mesh_format_of(path);
  if (format == io::MeshFormat::Drc) io::check_draco_options(options, path);
  check_mesh(mesh, "cannot write " + path);
  io::AtomicFile file(path);
  io::WriteProgress progress(options.progress, double(mesh.vertex_count() + mesh.triangle_count()));
  switch (format) {
    case io::MeshFormat::Ply: io::write_ply(file, mesh); break;
    case io::MeshFormat::Obj: io::write_obj(file, mesh); break;
    case io::MeshFormat::Stl: io::write_stl(file, mesh); break;
    case io::MeshFormat::Drc: io::write_drc(file, mesh, options); break;
    case io::MeshFormat::Glb: io::write_glb(file, mesh, options); break;
  }
  progress.check();
  file.commit();
  progress.finish();
}

void write_mesh(const std::string& path, const Mesh& mesh) { write_mesh(path, mesh, MeshWriteOptions{}); }

Mesh read_mesh(const std::string& path) {
  const io::MeshFormat format = io::mesh_format_of(path);
  return io::out_of_memory_is_input(path, [&] {
    const FileBytes file(path);
    const std::string_view bytes = file.bytes();
    switch (format) {
      case io::MeshFormat::Ply: return io::read_ply(path, bytes);
      case io::MeshFormat::Obj: return io::read_obj(path, bytes);
      case io::MeshFormat::Stl: return io::read_stl(path, bytes);
      case io::MeshFormat::Drc: return io::read_drc(path, bytes);
      case io::MeshFormat::Glb: return io::read_glb(path, bytes);
    }
    throw Error(ErrorCode::Internal, "unhandled mesh format");
  });
}

}  // namespace eg
