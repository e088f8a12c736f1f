// Link frame encoder and incremental decoder (see frame.hpp).
#include "kestrel/kernel/link/frame.hpp"

#include <boost/crc.hpp>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace kestrel::kernel::link {

namespace {
constexpr uint8_t kMagic0 = 'K', kMagic1 = 'L', kVersion = 1;
enum : uint8_t { kHeartbeat = 1, kEvent = 2, kSample = 3 };

void put32(std::vector<uint8_t>& o, uint32_t v) {
  for (int i = 0; i < 4; ++i) o.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put16(std::vector<uint8_t>& o, uint16_t v) {
  o.push_back(static_cast<uint8_t>(v));
  o.push_back(static_cast<uint8_t>(v >> 8));
}
void putf64(std::vector<uint8_t>& o, double d) {
  uint64_t u;
  std::memcpy(&u, &d, 8);
  for (int i = 0; i < 8; ++i) o.push_back(static_cast<uint8_t>(u >> (8 * i)));
}
void putstr(std::vector<uint8_t>& o, std::string_view s) {
  if (s.size() > 0xffff) throw std::length_error("link: name longer than 65535 bytes");
  put16(o, static_cast<uint16_t>(s.size()));
  o.insert(o.end(), s.begin(), s.end());
}
uint32_t get32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

/// Bounds-checked payload reader.
struct Reader {
  const uint8_t* p;
  size_t n, i = 0;
  bool ok = true;
  bool need(size_t k) {
    if (!ok || n - i < k) ok = false;
    return ok;
  }
  uint16_t u16() {
    if (!need(2)) return 0;
    uint16_t v = uint16_t(p[i] | p[i + 1] << 8);
    i += 2;
    return v;
  }
  uint32_t u32() {
    if (!need(4)) return 0;
    uint32_t v = get32(p + i);
    i += 4;
    return v;
  }
  double f64() {
    if (!need(8)) return 0;
    uint64_t u = 0;
    for (int k = 0; k < 8; ++k) u |= uint64_t(p[i + k]) << (8 * k);
    i += 8;
    double d;
    std::memcpy(&d, &u, 8);
    return d;
  }
  std::string str(size_t len) {
    if (!need(len)) return {};
    std::string s(reinterpret_cast<const char*>(p + i), len);
    i += len;
    return s;
  }
};

std::optional<Message> decode_payload(uint8_t type, const uint8_t* p, size_t n) {
  Reader r{p, n};
  switch (type) {
    case kHeartbeat: {
      Heartbeat h;
      h.t_s = r.f64();
      h.last_seq_received = r.u32();
      if (!r.ok || r.i != n || !std::isfinite(h.t_s)) return std::nullopt;
      return h;
    }
    case kEvent: {
      EventMsg e;
      e.name = r.str(r.u16());
      e.data_json = r.str(r.u32());
      if (!r.ok || r.i != n || e.name.empty()) return std::nullopt;
      return e;
    }
    case kSample: {
      SampleMsg s;
      s.name = r.str(r.u16());
      s.t_s = r.f64();
      uint16_t count = r.u16();
      if (count > kMaxSampleValues) return std::nullopt;
      for (uint16_t k = 0; k < count && r.ok; ++k) s.values.push_back(r.f64());
      if (!r.ok || r.i != n || s.name.empty() || !std::isfinite(s.t_s)) return std::nullopt;
      return s;
    }
    default:
      return std::nullopt;
  }
}
}  // namespace

uint32_t crc32(std::span<const uint8_t> bytes) {
  boost::crc_32_type c;
  c.process_bytes(bytes.data(), bytes.size());
  return c.checksum();
}

void encode(const Frame& f, std::vector<uint8_t>& out) {
  std::vector<uint8_t> payload;
  uint8_t type = 0;
  if (auto* h = std::get_if<Heartbeat>(&f.msg)) {
    type = kHeartbeat;
    putf64(payload, h->t_s);
    put32(payload, h->last_seq_received);
  } else if (auto* e = std::get_if<EventMsg>(&f.msg)) {
    type = kEvent;
    putstr(payload, e->name);
    put32(payload, static_cast<uint32_t>(e->data_json.size()));
    payload.insert(payload.end(), e->data_json.begin(), e->data_json.end());
  } else {
    const auto& s = std::get<SampleMsg>(f.msg);
    type = kSample;
    if (s.values.size() > kMaxSampleValues) throw std::length_error("link: more than 64 values in a sample");
    putstr(payload, s.name);
    putf64(payload, s.t_s);
    put16(payload, static_cast<uint16_t>(s.values.size()));
    for (double v : s.values) putf64(payload, v);
  }
  if (payload.size() > kMaxPayload) throw std::length_error("link: payload larger than 64 KiB");
  size_t start = out.size();
  out.push_back(kMagic0);
  out.push_back(kMagic1);
  out.push_back(kVersion);
  out.push_back(type);
  put32(out, f.seq);
  put32(out, static_cast<uint32_t>(payload.size()));
  out.insert(out.end(), payload.begin(), payload.end());
  put32(out, crc32(std::span<const uint8_t>(out.data() + start, out.size() - start)));
}

void FrameDecoder::feed(std::span<const uint8_t> bytes, std::vector<Frame>& out) {
  if (pos_ > 0 && pos_ == buf_.size()) buf_.clear(), pos_ = 0;
  buf_.insert(buf_.end(), bytes.begin(), bytes.end());
  for (;;) {
    size_t avail = buf_.size() - pos_;
    if (avail < 2) break;
    const uint8_t* p = buf_.data() + pos_;
    if (p[0] != kMagic0 || p[1] != kMagic1 || (avail >= 3 && p[2] != kVersion)) {
      ++pos_, ++stats_.resyncs;
      continue;
    }
    if (avail < kHeaderSize) break;
    uint32_t len = get32(p + 8);
    if (len > kMaxPayload) {
      ++stats_.oversize;
      pos_ += 2;
      continue;
    }
    size_t total = kHeaderSize + len + kTrailerSize;
    if (avail < total) break;
    uint32_t want = get32(p + kHeaderSize + len);
    if (crc32(std::span<const uint8_t>(p, kHeaderSize + len)) != want) {
      ++stats_.bad_checksum;
      pos_ += 2;  // the length may be corrupt too: resynchronise rather than trust it
      continue;
    }
    uint32_t seq = get32(p + 4);
    auto msg = decode_payload(p[3], p + kHeaderSize, len);
    pos_ += total;
    if (!msg) {
      ++stats_.bad_payload;
      continue;
    }
    if (last_seq_ && seq != *last_seq_ + 1 && seq > *last_seq_) stats_.seq_gaps += seq - *last_seq_ - 1;
    last_seq_ = seq;
    ++stats_.frames;
    out.push_back(Frame{seq, std::move(*msg)});
  }
  // Compact occasionally so the buffer does not grow without bound.
  if (pos_ > 4096 && pos_ * 2 > buf_.size()) {
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(pos_));
    pos_ = 0;
  }
}

}  // namespace kestrel::kernel::link
