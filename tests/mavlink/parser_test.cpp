// The streaming parser under bad input: noise, truncation, wrong CRC, unknown messages, bad flags —
// each dropped, counted under its kind, and the frames around it still found.
#include <gtest/gtest.h>

#include <random>

#include "kestrel/mavlink/crc.hpp"
#include "kestrel/mavlink/frame.hpp"
#include "kestrel/mavlink/parser.hpp"

namespace km = kestrel::mavlink;

namespace {

std::vector<std::uint8_t> heartbeat(std::uint8_t custom_mode) {
  km::Encoder enc(1, 1);
  km::msg::Heartbeat hb;
  hb.custom_mode = custom_mode, hb.mavlink_version = 3;
  std::vector<std::uint8_t> out;
  enc.encode(hb, out);
  return out;
}

std::vector<std::uint32_t> modes(km::Parser& p, const std::vector<std::uint8_t>& bytes, bool datagram = false) {
  std::vector<std::uint32_t> out;
  auto fn = [&](const km::Frame& f) { out.push_back(f.as<km::msg::Heartbeat>().custom_mode); };
  if (datagram)
    p.feed_datagram(bytes.data(), bytes.size(), fn);
  else
    p.feed(bytes.data(), bytes.size(), fn);
  return out;
}

void append(std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) { a.insert(a.end(), b.begin(), b.end()); }

}  // namespace

TEST(MavlinkParser, FindsFramesBetweenNoiseAndCountsTheSkippedBytes) {
  std::vector<std::uint8_t> s{0x00, 0x11, 0x22};
  append(s, heartbeat(1));
  append(s, {0x33, 0x44});
  append(s, heartbeat(2));
  km::Parser p;
  EXPECT_EQ(modes(p, s), (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(p.stats().bytes_skipped, 5u);
  EXPECT_EQ(p.stats().dropped(), 0u);
}

TEST(MavlinkParser, FeedingByteByByteGivesTheSameFrames) {
  std::vector<std::uint8_t> s;
  for (int i = 1; i <= 5; ++i) append(s, heartbeat(static_cast<std::uint8_t>(i)));
  km::Parser p;
  std::vector<std::uint32_t> got;
  for (auto b : s)
    for (auto m : modes(p, {b})) got.push_back(m);
  EXPECT_EQ(got, (std::vector<std::uint32_t>{1, 2, 3, 4, 5}));
}

TEST(MavlinkParser, WrongCrcIsDroppedAndTheNextFrameStillParses) {
  auto bad = heartbeat(1);
  bad[12] ^= 0x40;  // a payload bit flipped
  std::vector<std::uint8_t> s = bad;
  append(s, heartbeat(2));
  km::Parser p;
  EXPECT_EQ(modes(p, s), (std::vector<std::uint32_t>{2}));
  EXPECT_EQ(p.stats().bad_crc, 1u);
  EXPECT_EQ(p.stats().frames, 1u);
}

TEST(MavlinkParser, AFrameCutShortByAnotherIsRecovered) {
  // The first frame loses its last 5 bytes; the second starts right after. The parser reads the
  // first as a bad CRC over the second's bytes, then resynchronises and finds the second.
  auto cut = heartbeat(1);
  cut.resize(cut.size() - 5);
  std::vector<std::uint8_t> s = cut;
  append(s, heartbeat(2));
  km::Parser p;
  EXPECT_EQ(modes(p, s), (std::vector<std::uint32_t>{2}));
  EXPECT_GE(p.stats().bad_crc, 1u);
}

TEST(MavlinkParser, ADatagramEndingInsideAFrameCountsAsTruncated) {
  auto s = heartbeat(1);
  auto part = heartbeat(2);
  part.resize(8);
  append(s, part);
  km::Parser p;
  EXPECT_EQ(modes(p, s, true), (std::vector<std::uint32_t>{1}));
  EXPECT_EQ(p.stats().truncated, 1u);
  // The next datagram starts clean.
  EXPECT_EQ(modes(p, heartbeat(3), true), (std::vector<std::uint32_t>{3}));
}

TEST(MavlinkParser, UnknownMessagesAreDroppedAndCounted) {
  km::Encoder enc(1, 1);
  std::vector<std::uint8_t> s;
  const std::uint8_t payload[4] = {1, 2, 3, 4};
  enc.encode_raw(12345, 0, payload, 4, s);
  append(s, heartbeat(7));
  km::Parser p;
  EXPECT_EQ(modes(p, s), (std::vector<std::uint32_t>{7}));
  EXPECT_EQ(p.stats().unknown_message, 1u);
  EXPECT_EQ(p.stats().bad_crc, 0u);
}

TEST(MavlinkParser, ANoiseStartByteDoesNotSwallowTheFramesAfterIt) {
  // 0xFE (v1) with a length of 200 and an unknown id: were it skipped whole, both heartbeats after it
  // would be lost; at the end of the datagram its frame can never complete.
  std::vector<std::uint8_t> s{0xFE, 200, 0, 1, 1, 0xEE};
  append(s, heartbeat(1));
  append(s, heartbeat(2));
  km::Parser p;
  EXPECT_EQ(modes(p, s, true), (std::vector<std::uint32_t>{1, 2}));
  std::vector<std::uint8_t> t{0xFD, 250, 1, 0, 0, 1, 1, 0, 0, 0};  // a v2 start claiming 250 bytes
  append(t, heartbeat(3));
  km::Parser q;
  EXPECT_EQ(modes(q, t, true), (std::vector<std::uint32_t>{3}));
  EXPECT_GE(q.stats().truncated, 1u);
}

TEST(MavlinkParser, UnknownIncompatFlagsAndOverlongPayloadsAreMalformed) {
  auto flags = heartbeat(1);
  flags[2] = 0x02;  // no such incompatibility flag
  km::Parser p;
  EXPECT_TRUE(modes(p, flags, true).empty());
  EXPECT_EQ(p.stats().malformed, 1u);

  // A HEARTBEAT (9 bytes at most) with 12 payload bytes and a correct CRC.
  std::vector<std::uint8_t> f{0xFD, 12, 0, 0, 0, 1, 1, 0, 0, 0};
  for (int i = 0; i < 12; ++i) f.push_back(1);
  std::uint16_t crc = km::crc_accumulate(50, km::crc_x25(f.data() + 1, f.size() - 1));
  f.push_back(crc & 0xff);
  f.push_back(crc >> 8);
  km::Parser q;
  EXPECT_TRUE(modes(q, f, true).empty());
  EXPECT_EQ(q.stats().malformed, 1u);
}

TEST(MavlinkParser, RandomGarbageNeverYieldsAFrameAndTheStreamRecovers) {
  std::mt19937 rng(42);
  std::vector<std::uint8_t> garbage(20000);
  for (auto& b : garbage) b = static_cast<std::uint8_t>(rng() % 4 == 0 ? 0xFD : rng());
  km::Parser p;
  // Garbage passes the 16-bit CRC by chance at most ~once per 65536 candidate frames.
  EXPECT_LE(modes(p, garbage).size(), 1u);
  p.end_of_input();
  EXPECT_EQ(modes(p, heartbeat(9)), (std::vector<std::uint32_t>{9}));
}
