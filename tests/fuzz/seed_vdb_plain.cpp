// Writes the vdb_plain fuzz seeds (tests/fuzz/make_seeds.sh builds and runs it): small
// .vdb files as other OpenVDB tools write them. Usage: seed_vdb_plain OUT_DIR
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <string>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string out = argv[1];
  openvdb::initialize();
  auto write = [&](const std::string& name, openvdb::GridPtrVec grids, std::uint32_t compression) {
    openvdb::io::File file(out + "/" + name);
    file.setCompression(compression);
    file.write(grids);
  };
  using openvdb::io::COMPRESS_ACTIVE_MASK;
  using openvdb::io::COMPRESS_BLOSC;
  using openvdb::io::COMPRESS_ZIP;

  auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(3.0f, openvdb::Vec3f(1, 2, 3), 1.0f, 2.0f);
  sphere->setName("surface");
  write("seed_level_set.vdb", {sphere}, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);

  auto fog = openvdb::FloatGrid::create(0.0f);
  fog->setName("density");
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  fog->setTransform(openvdb::math::Transform::createLinearTransform(2.0));
  for (int x = 0; x < 4; ++x)
    for (int y = 0; y < 3; ++y)
      for (int z = 0; z < 3; ++z) fog->tree().setValue(openvdb::Coord(x + 10, y - 2, z), 0.25f * float(1 + x + y + z));
  write("seed_fog_zip.vdb", {fog}, COMPRESS_ZIP | COMPRESS_ACTIVE_MASK);

  auto half = openvdb::FloatGrid::create(0.0f);
  half->setName("half");
  half->setSaveFloatAsHalf(true);
  for (int i = 0; i < 60; ++i) half->tree().setValue(openvdb::Coord(i % 5, (i / 5) % 4, i / 20), float(i));
  write("seed_half.vdb", {half}, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);

  auto d = openvdb::DoubleGrid::create(-1.0);
  d->setName("d");
  d->tree().fill(openvdb::CoordBBox({0, 0, 0}, {9, 2, 2}), 3.5, true);
  auto i32 = openvdb::Int32Grid::create(0);
  i32->setName("i");
  i32->tree().fill(openvdb::CoordBBox({1, 1, 1}, {3, 3, 3}), 7, true);
  auto v = openvdb::Vec3SGrid::create();
  v->setName("velocity");
  v->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1, 2, 3));
  write("seed_vector_and_double.vdb", {v, d}, COMPRESS_ACTIVE_MASK);
  write("seed_int32_zip.vdb", {i32}, COMPRESS_ZIP | COMPRESS_ACTIVE_MASK);

  auto i64 = openvdb::Int64Grid::create(0);
  i64->setName("big");
  i64->tree().setValue(openvdb::Coord(1, 1, 1), std::int64_t(1) << 40);
  i64->tree().setValue(openvdb::Coord(2, 3, 4), -5);
  write("seed_int64_mask_only.vdb", {i64}, COMPRESS_ACTIVE_MASK);

  auto rot = openvdb::FloatGrid::create(0.0f);
  rot->setName("rotated");
  rot->tree().fill(openvdb::CoordBBox({0, 0, 0}, {2, 2, 2}), 1.0f, true);
  openvdb::Mat4d m(0., 1., 0., 0., -1., 0., 0., 0., 0., 0., 0.5, 0., 4., 5., 6., 1.);
  rot->setTransform(openvdb::math::Transform::createLinearTransform(m));
  auto tile = openvdb::FloatGrid::create(0.0f);  // an active tile of 8^3 and one of 128^3
  tile->setName("tiles");
  tile->tree().addTile(1, openvdb::Coord(0, 0, 0), 2.0f, true);
  tile->tree().addTile(2, openvdb::Coord(128, 0, 0), 3.0f, false);
  write("seed_rotated_zip.vdb", {rot}, COMPRESS_ZIP);
  write("seed_tiles_blosc.vdb", {tile}, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
  return 0;
}
