// Wire format of the links between nodes: length-prefixed binary frames with a CRC-32 and a sequence
// number. Layout (little-endian):
//
//   "KL" | version=1 | type | seq:u32 | payload_len:u32 | payload | crc32:u32 (over everything before it)
//
// Types: heartbeat (sender time f64, last sequence received u32), event (name, JSON data) and signal
// sample (name, time f64, up to 64 doubles). The decoder is incremental and never trusts the input:
// a bad magic makes it resynchronise on the next "KL", a bad checksum or a malformed payload drops
// that frame and counts it, a payload longer than kMaxPayload is refused.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace kestrel::kernel::link {

inline constexpr size_t kHeaderSize = 12;
inline constexpr size_t kTrailerSize = 4;
inline constexpr size_t kMaxPayload = 64 * 1024;
inline constexpr size_t kMaxSampleValues = 64;

struct Heartbeat {
  double t_s = 0;
  uint32_t last_seq_received = 0;
};
struct EventMsg {
  std::string name;
  std::string data_json;  ///< "null" when there is no data
};
struct SampleMsg {
  std::string name;
  double t_s = 0;
  std::vector<double> values;
};
using Message = std::variant<Heartbeat, EventMsg, SampleMsg>;

struct Frame {
  uint32_t seq = 0;
  Message msg;
};

/// Appends the encoded frame to `out`. Throws std::length_error for an oversize payload.
void encode(const Frame& f, std::vector<uint8_t>& out);

struct DecoderStats {
  uint64_t frames = 0;
  uint64_t bad_checksum = 0;
  uint64_t bad_payload = 0;
  uint64_t resyncs = 0;        ///< bytes skipped looking for a frame start
  uint64_t oversize = 0;
  uint64_t seq_gaps = 0;       ///< frames missing between consecutive sequence numbers
};

class FrameDecoder {
 public:
  /// Feeds bytes; complete valid frames are appended to `out`.
  void feed(std::span<const uint8_t> bytes, std::vector<Frame>& out);
  const DecoderStats& stats() const { return stats_; }
  size_t buffered() const { return buf_.size() - pos_; }

 private:
  std::vector<uint8_t> buf_;
  size_t pos_ = 0;
  DecoderStats stats_;
  std::optional<uint32_t> last_seq_;
};

uint32_t crc32(std::span<const uint8_t> bytes);

}  // namespace kestrel::kernel::link
