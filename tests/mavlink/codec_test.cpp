// The MAVLink codec: CRC, CRC_EXTRA, v2 framing with payload truncation, v1 reading, signing.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "kestrel/mavlink/crc.hpp"
#include "kestrel/mavlink/frame.hpp"
#include "kestrel/mavlink/parser.hpp"

namespace km = kestrel::mavlink;

namespace {

std::vector<km::Frame> parse(km::Parser& p, const std::vector<std::uint8_t>& bytes) {
  std::vector<km::Frame> out;
  p.feed(bytes.data(), bytes.size(), [&](const km::Frame& f) { out.push_back(f); });
  return out;
}

}  // namespace

TEST(MavlinkCrc, MatchesTheCheckValueOfCrc16Mcrf4xx) {
  // CRC-16/MCRF4XX of "123456789" is 0x6F91 (the catalogue's check value).
  const std::string s = "123456789";
  EXPECT_EQ(km::crc_x25(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), 0x6F91);
}

TEST(MavlinkCodec, HeartbeatFrameIsByteExact) {
  // HEARTBEAT from sysid 1 compid 1, seq 0: type quadrotor (2), autopilot PX4 (12), base_mode 0x81,
  // custom_mode 0, state active (4), version 3. Payload 9 bytes; checksum computed by hand from the
  // definition (CRC_EXTRA 50).
  km::Encoder enc(1, 1);
  km::msg::Heartbeat hb;
  hb.type = 2, hb.autopilot = 12, hb.base_mode = 0x81, hb.system_status = 4, hb.mavlink_version = 3;
  std::vector<std::uint8_t> out;
  ASSERT_EQ(enc.encode(hb, out), 10u + 9u + 2u);
  const std::vector<std::uint8_t> head{0xFD, 9, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 2, 12, 0x81, 4, 3};
  ASSERT_EQ(std::vector<std::uint8_t>(out.begin(), out.begin() + 19), head);
  std::uint16_t crc = km::crc_x25(out.data() + 1, 18);
  crc = km::crc_accumulate(50, crc);
  EXPECT_EQ(out[19], crc & 0xff);
  EXPECT_EQ(out[20], crc >> 8);
}

TEST(MavlinkCodec, TrailingZerosAreTruncatedAndRestoredOnDecode) {
  km::Encoder enc(1, 1);
  km::msg::CommandAck ack;  // 10 bytes with extensions; command=400 result=0, the rest zero
  ack.command = 400;
  std::vector<std::uint8_t> out;
  enc.encode(ack, out);
  EXPECT_EQ(out[1], 2);  // only the two bytes of `command` remain
  km::Parser p;
  auto frames = parse(p, out);
  ASSERT_EQ(frames.size(), 1u);
  const auto back = frames[0].as<km::msg::CommandAck>();
  EXPECT_EQ(back.command, 400);
  EXPECT_EQ(back.result, 0);
  EXPECT_EQ(back.target_system, 0);
}

TEST(MavlinkCodec, RoundTripsEveryFieldOfGlobalPositionInt) {
  km::Encoder enc(7, 9);
  km::msg::GlobalPositionInt g;
  g.time_boot_ms = 123456, g.lat = 583950000, g.lon = 155780000, g.alt = -12345, g.relative_alt = 30000;
  g.vx = -150, g.vy = 250, g.vz = -10, g.hdg = 35999;
  std::vector<std::uint8_t> out;
  enc.encode(g, out);
  km::Parser p;
  auto frames = parse(p, out);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].sysid, 7);
  EXPECT_EQ(frames[0].compid, 9);
  EXPECT_EQ(frames[0].msgid, 33u);
  const auto b = frames[0].as<km::msg::GlobalPositionInt>();
  EXPECT_EQ(b.time_boot_ms, g.time_boot_ms);
  EXPECT_EQ(b.lat, g.lat);
  EXPECT_EQ(b.lon, g.lon);
  EXPECT_EQ(b.alt, g.alt);
  EXPECT_EQ(b.relative_alt, g.relative_alt);
  EXPECT_EQ(b.vx, g.vx);
  EXPECT_EQ(b.vy, g.vy);
  EXPECT_EQ(b.vz, g.vz);
  EXPECT_EQ(b.hdg, g.hdg);
}

TEST(MavlinkCodec, SequenceNumbersCountUpAndWrap) {
  km::Encoder enc(1, 1);
  std::vector<std::uint8_t> out;
  for (int i = 0; i < 257; ++i) enc.encode(km::msg::MissionClearAll{}, out);
  km::Parser p;
  auto frames = parse(p, out);
  ASSERT_EQ(frames.size(), 257u);
  EXPECT_EQ(frames[255].seq, 255);
  EXPECT_EQ(frames[256].seq, 0);
}

TEST(MavlinkCodec, ReadsV1Frames) {
  // A v1 MISSION_ACK (id 47, CRC_EXTRA 153, base length 3): target 1/1, type 0.
  std::vector<std::uint8_t> f{0xFE, 3, 5, 255, 190, 47, 1, 1, 0};
  std::uint16_t crc = km::crc_accumulate(153, km::crc_x25(f.data() + 1, f.size() - 1));
  f.push_back(crc & 0xff);
  f.push_back(crc >> 8);
  km::Parser p;
  auto frames = parse(p, f);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].version, 1);
  EXPECT_EQ(frames[0].seq, 5);
  EXPECT_EQ(frames[0].sysid, 255);
  EXPECT_EQ(frames[0].as<km::msg::MissionAck>().target_system, 1);
  km::ParserOptions v2_only;
  v2_only.accept_v1 = false;
  km::Parser strict(v2_only);
  EXPECT_TRUE(parse(strict, f).empty());
}

TEST(MavlinkSigning, SignedFramesVerifyWithTheKeyAndFailWithAnother) {
  const auto key = km::key_from_passphrase("kestrel");
  km::Encoder enc(1, 1);
  enc.enable_signing({key, 3});
  enc.set_time(1767225600.0);  // 2026-01-01
  std::vector<std::uint8_t> out;
  enc.encode(km::msg::Heartbeat{}, out);
  EXPECT_EQ(out[2] & km::kIncompatSigned, km::kIncompatSigned);
  EXPECT_EQ(out.size(), 10u + 1u + 2u + 13u);

  km::Parser good({.key = key, .require_signed = true});
  auto frames = parse(good, out);
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_TRUE(frames[0].signature);
  EXPECT_EQ(frames[0].signature->link_id, 3);
  EXPECT_EQ(frames[0].signature->timestamp, km::signing_timestamp(1767225600.0));

  km::Parser wrong({.key = km::key_from_passphrase("other"), .require_signed = true});
  EXPECT_TRUE(parse(wrong, out).empty());
  EXPECT_EQ(wrong.stats().bad_signature, 1u);
  // Without a key the frame is accepted (the signature is reported, not checked).
  km::Parser nokey;
  EXPECT_EQ(parse(nokey, out).size(), 1u);
}

TEST(MavlinkSigning, ReplayedAndUnsignedFramesAreRefused) {
  const auto key = km::key_from_passphrase("kestrel");
  km::Encoder enc(1, 1);
  enc.enable_signing({key, 0});
  enc.set_time(1767225600.0);
  std::vector<std::uint8_t> first;
  enc.encode(km::msg::Heartbeat{}, first);
  km::Parser p({.key = key, .require_signed = true});
  EXPECT_EQ(parse(p, first).size(), 1u);
  EXPECT_TRUE(parse(p, first).empty());  // the same frame again: timestamp not newer
  EXPECT_EQ(p.stats().replayed, 1u);
  std::vector<std::uint8_t> next;
  enc.encode(km::msg::Heartbeat{}, next);  // same clock: the encoder still makes the timestamp grow
  EXPECT_EQ(parse(p, next).size(), 1u);
  km::Encoder plain(1, 1);
  std::vector<std::uint8_t> unsigned_frame;
  plain.encode(km::msg::Heartbeat{}, unsigned_frame);
  EXPECT_TRUE(parse(p, unsigned_frame).empty());
  EXPECT_EQ(p.stats().unsigned_refused, 1u);
}

TEST(MavlinkSigning, Sha256OfAbcIsTheStandardVector) {
  const std::string s = "abc";
  const auto h = km::sha256(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  EXPECT_EQ(h[0], 0xba);
  EXPECT_EQ(h[1], 0x78);
  EXPECT_EQ(h[31], 0xad);
}

TEST(MavlinkMessages, DefinitionsCarryTheOfficialCrcExtraAndLengths) {
  // Values from common.xml as published (mavgen's output): spot checks of the generated table.
  EXPECT_EQ(km::message_info(0)->crc_extra, 50);
  EXPECT_EQ(km::message_info(33)->crc_extra, 104);
  EXPECT_EQ(km::message_info(73)->crc_extra, 38);
  EXPECT_EQ(km::message_info(76)->crc_extra, 152);
  EXPECT_EQ(km::message_info(84)->crc_extra, 143);
  EXPECT_EQ(km::message_info(147)->crc_extra, 154);
  EXPECT_EQ(km::message_info(253)->crc_extra, 83);
  EXPECT_EQ(km::msg::MissionItemInt::kMinLength, 37);
  EXPECT_EQ(km::msg::MissionItemInt::kMaxLength, 38);
  EXPECT_EQ(km::message_info(9999), nullptr);
}
