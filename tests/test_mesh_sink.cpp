// Mesh sinks: pieces streamed to a file equal write_mesh of the assembled mesh byte for
// byte, the memory sink assembles exactly, bad pieces are refused, and an unfinished or
// failed sink leaves nothing behind.
#include <sys/resource.h>

#include <csignal>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "edgegroups/edgegroups.h"
#include "support/error_of.h"
#include "support/mesh_pieces.h"
#include "support/test_support.h"

namespace eg {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;
using test::error_of;

// A closed surface of a few thousand triangles: a torus, so vertex ids of the
// pieces' triangles reach far back into earlier pieces.
Mesh torus_mesh(bool normals, bool face_groups) {
  const Dims dims{40, 40, 24};
  const std::vector<float> field = test::torus_field(dims, {19.5, 19.5, 11.5}, 12.0, 5.0);
  ExtractOptions options = ExtractOptions::plain(0.0);
  options.normals = normals;
  options.face_groups = face_groups;
  return extract(test::view_of(field, dims), options);
}

struct Layout {
  bool normals, face_groups;
};
const Layout kLayouts[] = {{false, false}, {true, false}, {false, true}, {true, true}};

TEST(MeshSink, StreamedFilesEqualWholeMeshWrites) {
  test::TempDir dir;
  for (const Layout layout : kLayouts) {
    const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(layout.normals, layout.face_groups), 7);
    for (const char* ext : {"ply", "obj", "stl"}) {
      SCOPED_TRACE(std::string(ext) + (layout.normals ? " normals" : "") + (layout.face_groups ? " groups" : ""));
      const std::string streamed = dir.file(std::string("streamed.") + ext), whole = dir.file(std::string("whole.") + ext);
      test::stream_to(*mesh_file_sink(streamed), pieced);
      write_mesh(whole, pieced.mesh);
      const std::string bytes = test::read_file(streamed);
      EXPECT_GT(bytes.size(), 1000u);
      EXPECT_TRUE(bytes == test::read_file(whole));
    }
  }
}

TEST(MeshSink, MemorySinkAssemblesTheMesh) {
  for (const Layout layout : kLayouts) {
    const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(layout.normals, layout.face_groups), 5);
    Mesh assembled;
    test::stream_to(*mesh_memory_sink(assembled), pieced);
    EXPECT_TRUE(test::identical(assembled, pieced.mesh));
  }
}

TEST(MeshSink, StreamedPlyReadsBack) {
  test::TempDir dir;
  const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(true, true), 4);
  test::stream_to(*mesh_file_sink(dir.file("m.ply")), pieced);
  const Mesh back = read_mesh(dir.file("m.ply"));
  EXPECT_TRUE(back.positions == pieced.mesh.positions);
  EXPECT_TRUE(back.normals == pieced.mesh.normals);
  EXPECT_TRUE(back.triangles == pieced.mesh.triangles);
  // The header stays standard: its padding is a comment's trailing spaces.
  const std::string bytes = test::read_file(dir.file("m.ply"));
  EXPECT_THAT(bytes.substr(0, 80), HasSubstr("\ncomment written by edgegroups   "));
  EXPECT_THAT(bytes, HasSubstr("\nelement vertex " + std::to_string(pieced.mesh.vertex_count()) + "\n"));
  EXPECT_THAT(bytes, HasSubstr("\nproperty uchar edge_group\nend_header\n"));
}

TEST(MeshSink, EmptyStreamsGiveEmptyMeshFiles) {
  test::TempDir dir;
  for (const char* ext : {"ply", "obj", "stl"}) {
    const std::string streamed = dir.file(std::string("streamed.") + ext), whole = dir.file(std::string("whole.") + ext);
    mesh_file_sink(streamed)->finish();
    write_mesh(whole, Mesh{});
    EXPECT_TRUE(test::read_file(streamed) == test::read_file(whole)) << ext;
    EXPECT_EQ(read_mesh(streamed).triangle_count(), 0u);
  }
}

TEST(MeshSink, BadPiecesAreRefused) {
  test::TempDir dir;
  const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(true, true), 4);
  const MeshPiece good = pieced.pieces[0];
  ASSERT_GT(pieced.pieces[1].triangle_count, 0u);

  struct Case {
    const char* name;
    std::vector<MeshPiece> pieces;
    const char* message;
  };
  MeshPiece gap = pieced.pieces[1];
  gap.first_vertex += 1;
  MeshPiece ahead = pieced.pieces[0];
  ahead.triangle_count = pieced.pieces[1].triangle_count;  // triangles using vertices of piece 1
  ahead.triangles = pieced.pieces[1].triangles;
  ahead.face_groups = pieced.pieces[1].face_groups;
  MeshPiece no_normals = pieced.pieces[1];
  no_normals.normals = nullptr;
  MeshPiece no_groups = pieced.pieces[2];
  no_groups.face_groups = nullptr;
  MeshPiece no_positions = good;
  no_positions.positions = nullptr;
  const Case cases[] = {
      {"gap", {good, gap}, "starts at vertex"},
      {"ahead", {ahead}, "only"},
      {"normals", {good, no_normals}, "lacks normals"},
      {"groups", {good, pieced.pieces[1], no_groups}, "lacks face groups"},
      {"positions", {no_positions}, "has no positions"},
  };
  for (const Case& c : cases) {
    for (const char* name : {"m.ply", "m.obj", "m.stl", "m.drc", ""}) {
      SCOPED_TRACE(std::string(c.name) + " " + name);
      Mesh mesh;
      std::unique_ptr<MeshSink> sink = *name ? mesh_file_sink(dir.file(name)) : mesh_memory_sink(mesh);
      const std::string message = error_of(
          [&] {
            for (const MeshPiece& p : c.pieces) sink->append(p);
          },
          ErrorCode::InvalidArgument);
      EXPECT_THAT(message, HasSubstr(c.message));
      if (*name) {
        EXPECT_THAT(message, HasSubstr(dir.file(name)));
      }
    }
  }
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

TEST(MeshSink, RefusedPieceLeavesTheSinkUsable) {
  test::TempDir dir;
  const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(false, false), 3);
  auto sink = mesh_file_sink(dir.file("m.ply"));
  MeshPiece gap = pieced.pieces[0];
  gap.first_vertex = 5;
  error_of([&] { sink->append(gap); }, ErrorCode::InvalidArgument);
  test::stream_to(*sink, pieced);
  write_mesh(dir.file("whole.ply"), pieced.mesh);
  EXPECT_TRUE(test::read_file(dir.file("m.ply")) == test::read_file(dir.file("whole.ply")));
  EXPECT_THAT(error_of([&] { sink->finish(); }, ErrorCode::InvalidArgument), HasSubstr("twice"));
  EXPECT_THAT(error_of([&] { sink->append(pieced.pieces[0]); }, ErrorCode::InvalidArgument), HasSubstr("after finish"));
}

TEST(MeshSink, UnfinishedSinkLeavesNothing) {
  test::TempDir dir;
  const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(true, true), 4);
  for (const char* name : {"m.ply", "m.obj", "m.stl", "m.drc"}) {
    auto sink = mesh_file_sink(dir.file(name));
    for (std::size_t k = 0; k + 1 < pieced.pieces.size(); ++k) sink->append(pieced.pieces[k]);
    sink.reset();
    EXPECT_THAT(test::list_dir(dir.path()), IsEmpty()) << name;
  }
  // An existing target stays as it was.
  test::write_file(dir.file("m.ply"), "old");
  mesh_file_sink(dir.file("m.ply"))->append(pieced.pieces[0]);
  EXPECT_EQ(test::read_file(dir.file("m.ply")), "old");
  EXPECT_EQ(test::list_dir(dir.path()).size(), 1u);

  Mesh mesh;
  {
    auto sink = mesh_memory_sink(mesh);
    sink->append(pieced.pieces[0]);
  }
  EXPECT_EQ(mesh.vertex_count(), 0u);
}

TEST(MeshSink, UnwritableTargetIsAnIoError) {
  test::TempDir dir;
  for (const char* name : {"m.ply", "m.obj", "m.stl", "m.drc"}) {
    const std::string path = dir.file(std::string("missing/") + name);
    EXPECT_THAT(error_of([&] { mesh_file_sink(path); }, ErrorCode::IoError),
                HasSubstr(path + ": directory does not exist"));
  }
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

TEST(MeshSink, FailedWriteLeavesNothing) {
  test::TempDir dir;
  const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(true, true), 4);
  rlimit old;
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* old_handler = std::signal(SIGXFSZ, SIG_IGN);  // get EFBIG instead of being killed
  rlimit small = old;
  small.rlim_cur = 1 << 12;  // below even the .drc file
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string msg;
  for (const char* name : {"m.ply", "m.obj", "m.stl", "m.drc"})
    msg += error_of([&] { test::stream_to(*mesh_file_sink(dir.file(name)), pieced); }, ErrorCode::IoError) + "\n";
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(msg, "cannot write " + dir.file("m.ply") + ": file too large\ncannot write " + dir.file("m.obj") +
                     ": file too large\ncannot write " + dir.file("m.stl") + ": file too large\ncannot write " +
                     dir.file("m.drc") + ": file too large\n");
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

TEST(MeshSink, UnknownExtensionIsRefused) {
  test::TempDir dir;
  EXPECT_THAT(error_of([&] { mesh_file_sink(dir.file("m.xyz")); }, ErrorCode::InvalidArgument), HasSubstr(".drc"));
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

}  // namespace
}  // namespace eg
