// Runs f, expecting an eg::Error with `code`; returns its message (a test failure when
// nothing or the wrong code is thrown). Shared by the mesh writer, sink and Draco tests.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "edgegroups/edgegroups.h"

namespace eg::test {

template <class F>
std::string error_of(F&& f, ErrorCode code) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.code()), static_cast<int>(code)) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no eg::Error thrown";
  return "";
}

}  // namespace eg::test
