// The two pieces under the .vdb source's tile reads: the byte-bounded tile cache
// (io/tile_cache.h: one load per tile however many threads ask, least recently used
// dropped first, failed loads not cached) and the pread stream buffer
// (io/pread_streambuf.h: seeks, windows that end the stream, several buffers over one
// descriptor from several threads).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <istream>
#include <stdexcept>
#include <thread>

#include "io/pread_streambuf.h"
#include "io/tile_cache.h"
#include "support/test_support.h"

namespace eg::test {
namespace {

using Cache = io::TileCache<int>;

auto loader(int value, std::size_t bytes, int* calls) {
  return [=] {
    ++*calls;
    return std::make_pair(std::make_shared<const int>(value), bytes);
  };
}

TEST(TileCache, LoadsATileOnceAndKeepsItWhileItFits) {
  Cache cache(100);
  int calls = 0;
  EXPECT_EQ(*cache.get(7, loader(70, 40, &calls)), 70);
  EXPECT_EQ(*cache.get(7, loader(-1, 40, &calls)), 70);  // cached: the loader is not called
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(cache.loads(), 1u);
  EXPECT_EQ(cache.bytes(), 40u);
}

TEST(TileCache, DropsTheLeastRecentlyUsedBeyondTheCapacity) {
  Cache cache(100);
  int calls = 0;
  cache.get(1, loader(1, 40, &calls));
  cache.get(2, loader(2, 40, &calls));
  cache.get(1, loader(1, 40, &calls));  // 1 is now the most recent
  cache.get(3, loader(3, 40, &calls));  // 120 bytes: 2 goes
  EXPECT_EQ(cache.bytes(), 80u);
  EXPECT_EQ(calls, 3);
  cache.get(1, loader(1, 40, &calls));
  cache.get(3, loader(3, 40, &calls));
  EXPECT_EQ(calls, 3);
  cache.get(2, loader(2, 40, &calls));  // read again
  EXPECT_EQ(calls, 4);
  EXPECT_EQ(cache.bytes(), 80u);
}

TEST(TileCache, KeepsTheTileJustLoadedEvenIfItAloneIsTooBig) {
  Cache cache(10);
  int calls = 0;
  cache.get(1, loader(1, 4, &calls));
  const auto big = cache.get(2, loader(2, 50, &calls));
  EXPECT_EQ(*big, 2);
  EXPECT_EQ(cache.bytes(), 50u);  // tile 1 went, tile 2 stays
  cache.get(2, loader(2, 50, &calls));
  EXPECT_EQ(calls, 2);
}

TEST(TileCache, AFailedLoadIsNotCached) {
  Cache cache(100);
  EXPECT_THROW(cache.get(5, []() -> std::pair<std::shared_ptr<const int>, std::size_t> {
    throw std::runtime_error("read error");
  }),
               std::runtime_error);
  int calls = 0;
  EXPECT_EQ(*cache.get(5, loader(55, 1, &calls)), 55);
  EXPECT_EQ(calls, 1);
}

TEST(TileCache, ConcurrentReadersOfOneTileShareOneLoad) {
  Cache cache(1000);
  std::atomic<int> calls{0};
  std::vector<std::thread> threads;
  std::atomic<int> sum{0};
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&] {
      for (int key = 0; key < 50; ++key)
        sum += *cache.get(std::uint64_t(key), [&] {
          ++calls;
          std::this_thread::yield();
          return std::make_pair(std::make_shared<const int>(key), std::size_t(10));
        });
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(calls.load(), 50);  // 50 tiles of 10 bytes fit: each loaded once
  EXPECT_EQ(sum.load(), 8 * (49 * 50 / 2));
}

class PreadFile : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 300000; ++i) bytes_ += char('a' + i % 26);
    write_file(dir_.file("f.bin"), bytes_);
    fd_ = ::open(dir_.file("f.bin").c_str(), O_RDONLY);
    ASSERT_GE(fd_, 0);
  }
  void TearDown() override { ::close(fd_); }

  TempDir dir_;
  std::string bytes_;
  int fd_ = -1;
};

std::string read_n(std::istream& in, std::size_t n) {
  std::string s(n, '\0');
  in.read(s.data(), std::streamsize(n));
  s.resize(std::size_t(in.gcount()));
  return s;
}

TEST_F(PreadFile, ReadsAndSeeksAcrossChunks) {
  io::PreadStreambuf buffer(fd_, std::int64_t(bytes_.size()), "f.bin");
  std::istream in(&buffer);
  EXPECT_EQ(read_n(in, 100000), bytes_.substr(0, 100000));  // more than one read-ahead chunk
  EXPECT_EQ(std::int64_t(in.tellg()), 100000);
  in.seekg(250000);
  EXPECT_EQ(read_n(in, 10), bytes_.substr(250000, 10));
  in.seekg(-20, std::ios::cur);
  EXPECT_EQ(read_n(in, 5), bytes_.substr(249990, 5));
  in.seekg(-3, std::ios::end);
  EXPECT_EQ(read_n(in, 10), bytes_.substr(bytes_.size() - 3));
  EXPECT_TRUE(in.eof());
}

TEST_F(PreadFile, AWindowIsTheWholeStream) {
  io::PreadStreambuf buffer(fd_, std::int64_t(bytes_.size()), "f.bin");
  std::istream in(&buffer);
  buffer.window(1000, 1500);
  in.seekg(1000);
  EXPECT_EQ(read_n(in, 800), bytes_.substr(1000, 500));  // ends at the window's end
  in.clear();
  in.seekg(900);  // before the window: refused
  EXPECT_TRUE(in.fail());
  in.clear();
  buffer.window(0, std::int64_t(bytes_.size()));
  in.seekg(299990);
  EXPECT_EQ(read_n(in, 10), bytes_.substr(299990, 10));
}

TEST_F(PreadFile, BuffersOverOneDescriptorReadInParallel) {
  std::vector<std::thread> threads;
  std::atomic<int> good{0};
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      io::PreadStreambuf buffer(fd_, std::int64_t(bytes_.size()), "f.bin");
      std::istream in(&buffer);
      for (int i = 0; i < 200; ++i) {
        const std::int64_t at = (std::int64_t(t) * 7919 + i * 1237) % 290000;
        in.seekg(at);
        good += read_n(in, 64) == bytes_.substr(std::size_t(at), 64);
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(good.load(), 800);
}

TEST(PreadStreambuf, AReadErrorReachesTheReaderAsAnError) {
  io::PreadStreambuf buffer(/*fd=*/-1, 100, "gone.vdb");  // EBADF on the first read
  std::istream in(&buffer);
  in.exceptions(std::ios::badbit);
  char c;
  try {
    in.read(&c, 1);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::IoError);
    EXPECT_NE(std::string(e.what()).find("gone.vdb"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace eg::test
