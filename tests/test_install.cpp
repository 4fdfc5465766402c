// The installed package: `cmake --install`, then the README's minimal example is
// configured with find_package(edgegroups), built and run.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "support/test_support.h"

namespace {

int run(const std::string& cmd) {
  const int status = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(InstalledPackage, MinimalExampleBuildsAndRuns) {
  eg::test::TempDir tmp;
  const std::string prefix = tmp.file("prefix"), build = tmp.file("build");
  ASSERT_EQ(run("cmake --install '" EG_BINARY_DIR "' --prefix '" + prefix + "'"), 0);
  ASSERT_TRUE(eg::test::file_exists(prefix + "/include/edgegroups/edgegroups.h"));
  // The package can move: its CMake files name no path of this build or machine.
  const std::string config_dir = prefix + "/lib/cmake/edgegroups";
  const std::vector<std::string> files = eg::test::list_dir(config_dir);
  ASSERT_FALSE(files.empty());
  for (const std::string& name : files) {
    const std::string text = eg::test::read_file(config_dir + "/" + name);
    for (const std::string& path : {std::string(EG_SOURCE_DIR), std::string(EG_BINARY_DIR), std::string("/usr/lib/")})
      EXPECT_EQ(text.find(path), std::string::npos) << name << " names " << path;
  }
  std::string configure = "cmake -S '" EG_SOURCE_DIR "/examples/minimal' -B '" + build + "' -DCMAKE_PREFIX_PATH='" + prefix +
                          "' -DCMAKE_BUILD_TYPE=Release";
#ifdef EG_TEST_SANITIZE
  configure += " -DCMAKE_CXX_FLAGS='-fsanitize=address,undefined' -DCMAKE_EXE_LINKER_FLAGS='-fsanitize=address,undefined'";
#endif
  ASSERT_EQ(run(configure), 0) << configure;
  ASSERT_EQ(run("cmake --build '" + build + "'"), 0);
  EXPECT_EQ(run("'" + build + "/minimal'"), 0);
}

}  // namespace
