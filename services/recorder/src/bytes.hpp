#pragma once

// Little-endian serialization of MCAP fields: a writer appending to a byte vector and a bounds-
// checked reader over a span whose errors name the file offset.

#include <cstdint>
#include <cstring>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apo/recorder/mcap.hpp"

namespace apo::recorder {

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}

  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void bytes(std::span<const std::uint8_t> b) { out_.insert(out_.end(), b.begin(), b.end()); }
  void string(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    out_.insert(out_.end(), s.begin(), s.end());
  }
  void string_map(const StringMap& map) {
    const std::size_t at = begin_length32();
    for (const auto& [key, value] : map) {
      string(key);
      string(value);
    }
    end_length32(at);
  }
  void u16_u64_map(const std::map<std::uint16_t, std::uint64_t>& map) {
    u32(static_cast<std::uint32_t>(map.size() * 10));
    for (const auto& [key, value] : map) {
      u16(key);
      u64(value);
    }
  }

  // A record: opcode, a u64 length patched by end_record(), the content in between.
  std::size_t begin_record(Opcode op) {
    u8(static_cast<std::uint8_t>(op));
    const std::size_t at = out_.size();
    u64(0);
    return at;
  }
  void end_record(std::size_t at) { patch(at, out_.size() - at - 8, 8); }

  std::size_t size() const { return out_.size(); }

 private:
  void put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
  }
  void patch(std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      out_[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
    }
  }
  std::size_t begin_length32() {
    const std::size_t at = out_.size();
    u32(0);
    return at;
  }
  void end_length32(std::size_t at) { patch(at, out_.size() - at - 4, 4); }

  std::vector<std::uint8_t>& out_;
};

inline std::uint64_t load_le(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) {
    v = (v << 8) | p[i];
  }
  return v;
}

// Reads fields of one record's content; `base` is the content's file offset (for messages), and
// `what` names the record ("Channel record").
class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::uint64_t base, std::string what)
      : bytes_(bytes), base_(base), what_(std::move(what)) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(get(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get(4)); }
  std::uint64_t u64() { return get(8); }
  std::span<const std::uint8_t> bytes(std::uint64_t n) {
    need(n);
    const auto out = bytes_.subspan(at_, n);
    at_ += n;
    return out;
  }
  std::string string() {
    const std::uint32_t n = u32();
    const auto b = bytes(n);
    return std::string(b.begin(), b.end());
  }
  StringMap string_map() {
    ByteReader r(bytes(u32()), base_ + at_, what_);
    StringMap map;
    while (!r.done()) {
      std::string key = r.string();
      map[std::move(key)] = r.string();
    }
    return map;
  }
  std::map<std::uint16_t, std::uint64_t> u16_u64_map() {
    ByteReader r(bytes(u32()), base_ + at_, what_);
    std::map<std::uint16_t, std::uint64_t> map;
    while (!r.done()) {
      const std::uint16_t key = r.u16();
      map[key] = r.u64();
    }
    return map;
  }
  std::span<const std::uint8_t> rest() { return bytes(bytes_.size() - at_); }

  bool done() const { return at_ >= bytes_.size(); }
  std::uint64_t position() const { return at_; }
  std::uint64_t remaining() const { return bytes_.size() - at_; }

  [[noreturn]] void fail(const std::string& problem) const {
    throw McapError(what_ + " at offset " + std::to_string(base_) + ": " + problem);
  }

 private:
  void need(std::uint64_t n) const {
    if (n > bytes_.size() - at_) {
      fail("field at byte " + std::to_string(at_) + " needs " + std::to_string(n) +
           " bytes but the record has " + std::to_string(bytes_.size() - at_) + " left");
    }
  }
  std::uint64_t get(int n) {
    need(static_cast<std::uint64_t>(n));
    const std::uint64_t v = load_le(bytes_.data() + at_, n);
    at_ += static_cast<std::uint64_t>(n);
    return v;
  }

  std::span<const std::uint8_t> bytes_;
  std::uint64_t base_;
  std::string what_;
  std::uint64_t at_ = 0;
};

}  // namespace apo::recorder
