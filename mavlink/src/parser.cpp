// The streaming parser (parser.hpp).
#include "kestrel/mavlink/parser.hpp"

#include <algorithm>
#include <cstring>

#include "kestrel/mavlink/crc.hpp"

namespace kestrel::mavlink {

bool Parser::skip_unfinished() {
  if (pos_ >= buf_.size()) return false;
  // next() stopped at a start byte (it skips everything else): its frame needs bytes that will not come.
  ++stats_.truncated;
  ++pos_;
  return pos_ < buf_.size();
}

void Parser::compact() {
  if (pos_ == buf_.size()) {
    buf_.clear();
    pos_ = 0;
  } else if (pos_ > 4096) {
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(pos_));
    pos_ = 0;
  }
}

std::optional<Frame> Parser::next() {
  for (;;) {
    // Find a start byte.
    while (pos_ < buf_.size() && buf_[pos_] != kStxV2 && !(opt_.accept_v1 && buf_[pos_] == kStxV1)) {
      ++pos_;
      ++stats_.bytes_skipped;
    }
    const std::size_t avail = buf_.size() - pos_;
    if (avail < 3) return std::nullopt;
    const std::uint8_t* p = buf_.data() + pos_;
    const bool v2 = p[0] == kStxV2;
    const std::size_t header = v2 ? 10 : 6;
    const std::uint8_t len = p[1];
    const std::uint8_t incompat = v2 ? p[2] : 0;
    auto reject = [&](std::uint64_t& counter) { ++counter, ++pos_; };  // resync one byte on
    if (incompat & ~kIncompatSigned) {
      reject(stats_.malformed);
      continue;
    }
    const bool is_signed = incompat & kIncompatSigned;
    const std::size_t total = header + len + 2 + (is_signed ? 13 : 0);
    if (avail < total) return std::nullopt;

    Frame f;
    f.version = v2 ? 2 : 1;
    f.len = len;
    if (v2) {
      f.incompat_flags = incompat, f.compat_flags = p[3], f.seq = p[4], f.sysid = p[5], f.compid = p[6];
      f.msgid = p[7] | (p[8] << 8) | (static_cast<std::uint32_t>(p[9]) << 16);
    } else {
      f.seq = p[2], f.sysid = p[3], f.compid = p[4], f.msgid = p[5];
    }
    const MessageInfo* info = message_info(f.msgid);
    if (!info) {  // cannot be checked: maybe noise that looks like a start, so resync one byte on
      reject(stats_.unknown_message);
      continue;
    }
    std::uint16_t crc = crc_x25(p + 1, header - 1 + len);
    crc = crc_accumulate(info->crc_extra, crc);
    if ((crc & 0xff) != p[header + len] || (crc >> 8) != p[header + len + 1]) {
      reject(stats_.bad_crc);
      continue;
    }
    if (len > info->max_length || (!v2 && len < info->min_length)) {
      reject(stats_.malformed);
      continue;
    }
    if (is_signed) {
      const std::uint8_t* s = p + header + len + 2;
      Signature sig;
      sig.link_id = s[0];
      for (int i = 0; i < 6; ++i) sig.timestamp |= static_cast<std::uint64_t>(s[1 + i]) << (8 * i);
      std::copy(s + 7, s + 13, sig.bytes.begin());
      if (opt_.key) {
        if (frame_signature(*opt_.key, p, total - 6) != sig.bytes) {
          reject(stats_.bad_signature);
          continue;
        }
        const std::uint32_t link = (static_cast<std::uint32_t>(f.sysid) << 16) | (f.compid << 8) | sig.link_id;
        auto [it, fresh] = last_timestamp_.try_emplace(link, sig.timestamp);
        if (!fresh) {
          if (sig.timestamp <= it->second) {
            ++stats_.replayed;
            pos_ += total;
            continue;
          }
          it->second = sig.timestamp;
        }
      }
      f.signature = sig;
    } else if (opt_.key && opt_.require_signed) {
      ++stats_.unsigned_refused;
      pos_ += total;
      continue;
    }
    std::memcpy(f.payload.data(), p + header, len);
    pos_ += total;
    ++stats_.frames;
    return f;
  }
}

}  // namespace kestrel::mavlink
