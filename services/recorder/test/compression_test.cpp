// Chunk compression: every codec round-trips; corrupt input and wrong sizes are McapErrors.

#include "apo/recorder/compression.hpp"

#include <random>

#include <gtest/gtest.h>

#include "apo/recorder/mcap.hpp"

namespace apo::recorder {
namespace {

std::vector<std::uint8_t> sample(std::size_t n) {
  std::mt19937 rng(3);
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = static_cast<std::uint8_t>(i % 64 < 48 ? i / 64 : rng());
  }
  return v;
}

TEST(CompressionTest, NamesRoundTrip) {
  for (const Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    EXPECT_EQ(compression_from_string(to_string(c)), c);
  }
  EXPECT_EQ(compression_from_string("none"), Compression::kNone);
  EXPECT_FALSE(compression_from_string("gzip").has_value());
}

TEST(CompressionTest, EveryCodecRoundTrips) {
  for (const Compression c : {Compression::kLz4, Compression::kZstd}) {
    for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{100000}}) {
      Compressor compressor(c);
      const auto input = sample(n);
      std::vector<std::uint8_t> packed;
      compressor.compress(input, packed);
      std::vector<std::uint8_t> unpacked;
      decompress(to_string(c), packed, input.size(), unpacked);
      EXPECT_EQ(unpacked, input) << to_string(c) << " " << n;
      if (n == 100000) {
        EXPECT_LT(packed.size(), input.size() / 2) << to_string(c);
      }
    }
  }
}

TEST(CompressionTest, CorruptOrMisdeclaredInputIsAnError) {
  for (const Compression c : {Compression::kLz4, Compression::kZstd}) {
    Compressor compressor(c);
    const auto input = sample(5000);
    std::vector<std::uint8_t> packed;
    compressor.compress(input, packed);
    std::vector<std::uint8_t> out;
    EXPECT_THROW(decompress(to_string(c), packed, input.size() + 1, out), McapError);
    EXPECT_THROW(decompress(to_string(c), packed, input.size() - 1, out), McapError);
    auto cut = packed;
    cut.resize(cut.size() / 2);
    EXPECT_THROW(decompress(to_string(c), cut, input.size(), out), McapError);
    auto garbage = packed;
    for (std::size_t i = 0; i < 16 && i < garbage.size(); ++i) {
      garbage[i] ^= 0x5A;
    }
    EXPECT_THROW(decompress(to_string(c), garbage, input.size(), out), McapError);
  }
  std::vector<std::uint8_t> out;
  EXPECT_THROW(decompress("brotli", sample(10), 10, out), McapError);
  EXPECT_THROW(decompress("", sample(10), 11, out), McapError);
}

}  // namespace
}  // namespace apo::recorder
