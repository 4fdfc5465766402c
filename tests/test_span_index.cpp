// The brick index answers exactly what a scan of every brick answers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "accel/span_index.h"

namespace eg {
namespace {

std::vector<std::uint32_t> brute_force(const std::vector<ValueSpan>& spans, double v) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < spans.size(); ++i)
    if (spans[i].lo < v && v <= spans[i].hi) out.push_back(i);
  return out;
}

TEST(SpanIndex, MatchesBruteForceOnRandomSpans) {
  std::mt19937 rng(11);
  for (int round = 0; round < 20; ++round) {
    const int n = 1 + int(rng() % 3000);
    // Integer-valued ends make ties between queries and ends common.
    std::uniform_int_distribution<int> value(0, 60);
    std::vector<ValueSpan> spans(static_cast<std::size_t>(n));
    for (auto& s : spans) {
      int a = value(rng), b = value(rng);
      if (a > b) std::swap(a, b);
      s = {double(a), double(b)};
    }
    const SpanIndex index(spans);
    for (double v = -1; v <= 61; v += 0.5) ASSERT_EQ(index.active(v), brute_force(spans, v)) << "round " << round << " v " << v;
  }
}

TEST(SpanIndex, ConstantAndNaNBricksAreNeverActive) {
  const std::vector<ValueSpan> spans{{5, 5}, {std::nan(""), 3}, {1, 9}, {2, std::nan("")}};
  const SpanIndex index(spans);
  EXPECT_EQ(index.active(5), std::vector<std::uint32_t>{2});
  EXPECT_TRUE(index.active(1).empty());  // lo < v fails: every sample is >= 1
  EXPECT_EQ(index.active(9), std::vector<std::uint32_t>{2});  // the sample 1 is below, 9 is not
  EXPECT_TRUE(index.active(std::nan("")).empty());
  EXPECT_EQ(index.size(), 4u);
}

TEST(SpanIndex, EmptyIndex) {
  const SpanIndex index({});
  EXPECT_TRUE(index.active(0.0).empty());
}

}  // namespace
}  // namespace eg
