#include "apo/recorder/compression.hpp"

#include <zstd.h>

#include <lz4frame.h>

#include "apo/recorder/mcap.hpp"

namespace apo::recorder {

struct Compressor::Context {
  Context() = default;
  ~Context() { ZSTD_freeCCtx(zstd); }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  Context(Context&&) = delete;
  Context& operator=(Context&&) = delete;
  ZSTD_CCtx* zstd = nullptr;
};

std::string_view to_string(Compression compression) {
  switch (compression) {
    case Compression::kNone:
      return "";
    case Compression::kLz4:
      return "lz4";
    case Compression::kZstd:
      return "zstd";
  }
  return "";
}

std::optional<Compression> compression_from_string(std::string_view name) {
  if (name.empty() || name == "none") {
    return Compression::kNone;
  }
  if (name == "lz4") {
    return Compression::kLz4;
  }
  if (name == "zstd") {
    return Compression::kZstd;
  }
  return std::nullopt;
}

Compressor::Compressor(Compression compression, int level)
    : compression_(compression), level_(level), context_(std::make_unique<Context>()) {
  if (compression_ == Compression::kZstd) {
    context_->zstd = ZSTD_createCCtx();
    if (context_->zstd == nullptr) {
      throw McapError("zstd: cannot create a compression context");
    }
  }
}

Compressor::~Compressor() = default;

void Compressor::compress(std::span<const std::uint8_t> input, std::vector<std::uint8_t>& output) {
  switch (compression_) {
    case Compression::kNone:
      output.assign(input.begin(), input.end());
      return;
    case Compression::kZstd: {
      output.resize(ZSTD_compressBound(input.size()));
      const std::size_t n = ZSTD_compressCCtx(context_->zstd, output.data(), output.size(),
                                              input.data(), input.size(), level_ == 0 ? 1 : level_);
      if (ZSTD_isError(n) != 0) {
        throw McapError(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
      }
      output.resize(n);
      return;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = input.size();
      prefs.compressionLevel = level_;
      output.resize(LZ4F_compressFrameBound(input.size(), &prefs));
      const std::size_t n =
          LZ4F_compressFrame(output.data(), output.size(), input.data(), input.size(), &prefs);
      if (LZ4F_isError(n) != 0) {
        throw McapError(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
      }
      output.resize(n);
      return;
    }
  }
}

void decompress(std::string_view compression, std::span<const std::uint8_t> input,
                std::uint64_t uncompressed_size, std::vector<std::uint8_t>& output) {
  const auto kind = compression_from_string(compression);
  if (!kind || compression == "none") {
    throw McapError("unknown chunk compression '" + std::string(compression) + "'");
  }
  switch (*kind) {
    case Compression::kNone:
      if (input.size() != uncompressed_size) {
        throw McapError("uncompressed chunk holds " + std::to_string(input.size()) +
                        " bytes but declares " + std::to_string(uncompressed_size));
      }
      output.assign(input.begin(), input.end());
      return;
    case Compression::kZstd: {
      // A corrupt size field must not make us allocate gigabytes: the frame knows its size.
      const unsigned long long frame_size = ZSTD_getFrameContentSize(input.data(), input.size());
      if (frame_size == ZSTD_CONTENTSIZE_ERROR) {
        throw McapError("zstd: not a zstd frame");
      }
      if (frame_size != ZSTD_CONTENTSIZE_UNKNOWN && frame_size != uncompressed_size) {
        throw McapError("zstd frame holds " + std::to_string(frame_size) +
                        " bytes but the chunk declares " + std::to_string(uncompressed_size));
      }
      output.resize(uncompressed_size);
      const std::size_t n =
          ZSTD_decompress(output.data(), output.size(), input.data(), input.size());
      if (ZSTD_isError(n) != 0) {
        throw McapError(std::string("zstd: ") + ZSTD_getErrorName(n));
      }
      if (n != uncompressed_size) {
        throw McapError("zstd chunk decompresses to " + std::to_string(n) + " bytes but declares " +
                        std::to_string(uncompressed_size));
      }
      return;
    }
    case Compression::kLz4: {
      LZ4F_dctx* dctx = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION)) != 0) {
        throw McapError("lz4: cannot create a decompression context");
      }
      // As for zstd: the frame header's content size, when present, must agree.
      LZ4F_frameInfo_t info{};
      std::size_t in_at = input.size();
      const std::size_t header = LZ4F_getFrameInfo(dctx, &info, input.data(), &in_at);
      if (LZ4F_isError(header) != 0) {
        const std::string error = LZ4F_getErrorName(header);
        LZ4F_freeDecompressionContext(dctx);
        throw McapError("lz4: " + error);
      }
      if (info.contentSize != 0 && info.contentSize != uncompressed_size) {
        LZ4F_freeDecompressionContext(dctx);
        throw McapError("lz4 frame holds " + std::to_string(info.contentSize) +
                        " bytes but the chunk declares " + std::to_string(uncompressed_size));
      }
      output.resize(uncompressed_size);
      std::size_t out_at = 0;
      std::size_t hint = 1;
      while (hint != 0 && in_at < input.size()) {
        std::size_t out_n = output.size() - out_at;
        std::size_t in_n = input.size() - in_at;
        hint = LZ4F_decompress(dctx, output.data() + out_at, &out_n, input.data() + in_at, &in_n,
                               nullptr);
        if (LZ4F_isError(hint) != 0) {
          const std::string error = LZ4F_getErrorName(hint);
          LZ4F_freeDecompressionContext(dctx);
          throw McapError("lz4: " + error);
        }
        in_at += in_n;
        out_at += out_n;
        if (in_n == 0 && out_n == 0) {
          break;  // no progress: the output is full but the frame goes on
        }
      }
      LZ4F_freeDecompressionContext(dctx);
      if (hint != 0) {
        throw McapError("lz4 chunk: incomplete frame or more data than the " +
                        std::to_string(uncompressed_size) + " bytes it declares");
      }
      if (out_at != uncompressed_size) {
        throw McapError("lz4 chunk decompresses to " + std::to_string(out_at) +
                        " bytes but declares " + std::to_string(uncompressed_size));
      }
      return;
    }
  }
}

}  // namespace apo::recorder
