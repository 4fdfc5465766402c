// A hostile input refused as the project asks: by the library, Error(InvalidInput) with
// one line naming the problem; by the CLI, exit 2, one line on stderr, no output file.
// Shared by the .vdb layout tests (apron, index).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "support/error_of.h"
#include "support/test_support.h"

namespace eg::test {

// read() must throw Error(InvalidInput) whose one-line message contains `part`.
template <class F>
void expect_refused(F&& read, const std::string& part) {
  const std::string m = error_of(read, ErrorCode::InvalidInput);
  EXPECT_NE(m.find(part), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

// `edgegroups ARGS`, which would write `output`, must exit 2 with one line on stderr
// containing `part` and leave no `output`.
inline void expect_cli_refuses(const std::string& args, const std::string& output, const std::string& part) {
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(part), std::string::npos) << r.err;
  EXPECT_FALSE(file_exists(output));
}

}  // namespace eg::test
