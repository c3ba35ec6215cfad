#pragma once

/// Chunk compression: the MCAP registry's "" (none), "lz4" (LZ4 frame format) and "zstd" (a
/// Zstandard frame).

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace apo::recorder {

enum class Compression { kNone, kLz4, kZstd };

/// "" for kNone, "lz4", "zstd": the Chunk record's compression field.
std::string_view to_string(Compression compression);
/// From the Chunk field (""), or from a command line or config ("none" too); nullopt if unknown.
std::optional<Compression> compression_from_string(std::string_view name);

/// Compresses chunk records. Keeps its codec context between calls (one per writer).
class Compressor {
 public:
  /// level 0 = the codec's default fast level.
  explicit Compressor(Compression compression, int level = 0);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;
  Compressor(Compressor&&) = delete;
  Compressor& operator=(Compressor&&) = delete;

  Compression compression() const { return compression_; }
  /// Compresses `input` into `output` (resized to the compressed size). Not for kNone.
  /// @throws McapError if the codec fails.
  void compress(std::span<const std::uint8_t> input, std::vector<std::uint8_t>& output);

 private:
  struct Context;
  Compression compression_;
  int level_;
  std::unique_ptr<Context> context_;
};

/// Decompresses a chunk's records into `output`, which must come out exactly `uncompressed_size`
/// bytes long. `compression` is the Chunk record's field.
/// @throws McapError on an unknown compression, corrupt input or a size mismatch.
void decompress(std::string_view compression, std::span<const std::uint8_t> input,
                std::uint64_t uncompressed_size, std::vector<std::uint8_t>& output);

}  // namespace apo::recorder
