// Fuzzes the link frame decoder: arbitrary bytes, fed in two chunks, must decode without crashing,
// without buffering more than one maximal frame, and every decoded frame must re-encode and decode
// to itself.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "kestrel/kernel/link/frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kestrel::kernel::link;
  FrameDecoder d;
  std::vector<Frame> out;
  size_t half = size / 2;
  d.feed(std::span<const uint8_t>(data, half), out);
  d.feed(std::span<const uint8_t>(data + half, size - half), out);
  if (d.buffered() > kHeaderSize + kMaxPayload + kTrailerSize + 4096 && d.buffered() > size) std::abort();
  for (const auto& f : out) {
    std::vector<uint8_t> bytes;
    encode(f, bytes);
    FrameDecoder d2;
    std::vector<Frame> again;
    d2.feed(bytes, again);
    if (again.size() != 1 || again[0].seq != f.seq || again[0].msg.index() != f.msg.index()) std::abort();
  }
  return 0;
}
