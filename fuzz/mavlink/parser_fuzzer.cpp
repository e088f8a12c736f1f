// libFuzzer target over the MAVLink parser: any bytes, fed as a stream in pieces, as datagrams, and
// to a parser that checks signatures. Nothing may crash, and the accounting must hold: every frame
// handed out is one the parser counted, and its payload fits its message.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "kestrel/mavlink/messages.hpp"
#include "kestrel/mavlink/parser.hpp"

namespace km = kestrel::mavlink;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::uint64_t out = 0;
  auto check = [&out](const km::Frame& f) {
    const km::MessageInfo* info = km::message_info(f.msgid);
    if (!info || f.len > info->max_length) std::abort();
    ++out;
  };
  km::Parser stream;
  const std::size_t cut = size ? data[0] % (size + 1) : 0;  // split the stream where the first byte says
  stream.feed(data, cut, check);
  stream.feed(data + cut, size - cut, check);
  stream.end_of_input(check);
  if (stream.stats().frames != out) std::abort();

  km::ParserOptions signed_only;
  signed_only.key = km::key_from_passphrase("fuzz");
  signed_only.require_signed = true;
  km::Parser datagrams(signed_only);
  out = 0;
  for (std::size_t i = 0; i < size;) {
    const std::size_t n = std::min<std::size_t>(size - i, 1 + data[i] % 64);
    datagrams.feed_datagram(data + i, n, check);
    i += n;
  }
  if (datagrams.stats().frames != out) std::abort();
  return 0;
}
