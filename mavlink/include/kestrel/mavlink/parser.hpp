// A streaming MAVLink parser: bytes in (from a serial stream or UDP datagrams), whole valid frames out.
// Everything else is dropped and counted by kind, and the parser resynchronises on the next start
// byte: a frame with a wrong CRC, an unknown incompatibility flag, a bad length or a message Kestrel
// does not know (no CRC_EXTRA to check it with) is dropped and the search resumes one byte after its
// start byte, so a valid frame that garbage seemed to cover is still found. (Skipping an unknown
// frame whole would let one noise byte 0xFE swallow the valid frames after it.) Start bytes inside a
// dropped frame may therefore add counts of their own.
// With a signing key, signed frames are checked (signature, and a timestamp that must grow per
// link), and unsigned frames are refused when `require_signed` is set. Nothing here throws or
// allocates per frame; any byte sequence is safe to feed (fuzzed: fuzz/mavlink/).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "kestrel/mavlink/frame.hpp"

namespace kestrel::mavlink {

struct ParserStats {
  std::uint64_t frames = 0;             ///< accepted
  std::uint64_t bad_crc = 0;
  std::uint64_t unknown_message = 0;    ///< well-formed but not in messages.hpp
  std::uint64_t truncated = 0;          ///< input (a datagram) ended inside a frame
  std::uint64_t malformed = 0;          ///< unknown incompat flag, payload longer than the message, short v1
  std::uint64_t bad_signature = 0;
  std::uint64_t unsigned_refused = 0;   ///< unsigned while signing is required
  std::uint64_t replayed = 0;           ///< signature timestamp not newer than the last on its link
  std::uint64_t bytes_skipped = 0;      ///< bytes outside any frame (noise before a start byte)
  /// Frames dropped for any reason (not counting skipped noise bytes).
  std::uint64_t dropped() const {
    return bad_crc + unknown_message + truncated + malformed + bad_signature + unsigned_refused + replayed;
  }
};

struct ParserOptions {
  bool accept_v1 = true;
  std::optional<SigningKey> key;  ///< check signatures with this key
  bool require_signed = false;    ///< with a key: refuse unsigned frames
};

class Parser {
 public:
  explicit Parser(ParserOptions options = {}) : opt_(std::move(options)) {}

  /// Stream input: a frame may span several calls. `on_frame(const Frame&)` is called per valid frame.
  template <class F>
  void feed(const std::uint8_t* data, std::size_t len, F&& on_frame) {
    buf_.insert(buf_.end(), data, data + len);
    while (auto f = next()) on_frame(*f);
    compact();
  }
  /// One datagram: like feed(), then end_of_input().
  template <class F>
  void feed_datagram(const std::uint8_t* data, std::size_t len, F&& on_frame) {
    feed(data, len, on_frame);
    end_of_input(on_frame);
  }
  /// The input ended (a datagram, a file): a start byte whose frame cannot be complete any more
  /// counts as truncated, and the search resumes after it, so frames that an unfinished one seemed to
  /// cover are still handed to `on_frame`. Nothing is left pending.
  template <class F>
  void end_of_input(F&& on_frame) {
    while (pos_ < buf_.size()) {
      while (auto f = next()) on_frame(*f);
      if (!skip_unfinished()) break;
    }
    buf_.clear();
    pos_ = 0;
  }
  void end_of_input() {
    end_of_input([](const Frame&) {});
  }
  const ParserStats& stats() const { return stats_; }

 private:
  /// The next valid frame in the buffer, or nothing when more input is needed.
  std::optional<Frame> next();
  /// At an unfinished frame's start byte: counts it truncated, steps over it; false at the end.
  bool skip_unfinished();
  void compact();

  ParserOptions opt_;
  std::vector<std::uint8_t> buf_;
  std::size_t pos_ = 0;  // start of the unparsed bytes in buf_
  ParserStats stats_;
  std::map<std::uint32_t, std::uint64_t> last_timestamp_;  // (sysid, compid, link id) -> timestamp
};

}  // namespace kestrel::mavlink
