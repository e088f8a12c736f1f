// Topics, broker addresses, the payload codec, the track kind's data and the dedup set
// (fleet/src/topics.cpp, message.cpp, track.cpp, subscriber.cpp's SeenSet): no broker needed.
#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <string>

#include "kestrel/fleet/message.hpp"
#include "kestrel/fleet/subscriber.hpp"
#include "kestrel/fleet/topics.hpp"
#include "kestrel/fleet/track.hpp"

namespace kestrel::fleet {
namespace {

TEST(FleetTopics, KindsHaveTheDocumentedQosAndRetention) {
  EXPECT_EQ(qos_of(Kind::telemetry), 0);
  EXPECT_EQ(qos_of(Kind::state), 1);
  EXPECT_EQ(qos_of(Kind::status), 1);
  for (Kind k : {Kind::transition, Kind::saliency, Kind::event, Kind::track}) {
    EXPECT_EQ(qos_of(k), 1);  // at least once; the subscriber's dedup makes it exactly once
    EXPECT_TRUE(exactly_once(k));
    EXPECT_FALSE(retained(k));
  }
  EXPECT_TRUE(retained(Kind::state));
  EXPECT_TRUE(retained(Kind::status));
  EXPECT_FALSE(exactly_once(Kind::telemetry));
  EXPECT_FALSE(exactly_once(Kind::state));
  EXPECT_FALSE(exactly_once(Kind::status));
}

TEST(FleetTopics, TopicStringsRoundTrip) {
  for (Kind k : kAllKinds) {
    const std::string t = topic_string({"sar-1", "uav.3", k});
    EXPECT_EQ(t, "kestrel/v1/sar-1/uav.3/" + std::string(kind_name(k)));
    const auto back = parse_topic(t);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->fleet, "sar-1");
    EXPECT_EQ(back->vehicle, "uav.3");
    EXPECT_EQ(back->kind, k);
  }
  EXPECT_EQ(fleet_filter("+"), "kestrel/v1/+/+/+");
  EXPECT_EQ(fleet_filter("a"), "kestrel/v1/a/+/+");
}

TEST(FleetTopics, RejectsWildcardsAndStrangeTopics) {
  EXPECT_THROW(topic_string({"a/b", "v", Kind::state}), std::invalid_argument);
  EXPECT_THROW(topic_string({"a", "+", Kind::state}), std::invalid_argument);
  EXPECT_THROW(topic_string({"a", "", Kind::state}), std::invalid_argument);
  EXPECT_THROW(fleet_filter("#"), std::invalid_argument);
  for (const char* t : {"", "kestrel/v1", "kestrel/v1/a/b", "kestrel/v1/a/b/c", "kestrel/v2/a/b/state",
                        "kestrel/v1/a/b/state/x", "kestrel/v1//b/state", "kestrel/v1/a/b c/state"})
    EXPECT_FALSE(parse_topic(t)) << t;
}

TEST(FleetTopics, ParsesBrokerAddresses) {
  const auto b = parse_broker("127.0.0.1:1883");
  EXPECT_EQ(b.host, "127.0.0.1");
  EXPECT_EQ(b.port, 1883);
  EXPECT_EQ(parse_broker("broker.local:65535").port, 65535);
  for (const char* bad : {"", "host", ":1883", "host:", "host:0", "host:65536", "host:12x", "host:-1"}) {
    try {
      parse_broker(bad, "--mqtt");
      ADD_FAILURE() << bad;
    } catch (const core::InputError& e) {
      EXPECT_EQ(e.source, "--mqtt");
      EXPECT_NE(std::string(e.what()).find("HOST:PORT"), std::string::npos);
    }
  }
}

Message sample() {
  Message m;
  m.kind = Kind::transition;
  m.fleet = "f";
  m.vehicle = "uav1";
  m.session = "s1";
  m.seq = 7;
  m.t_s = 12.25;
  m.data = R"({"entered":["scan"],"exited":["transit"]})";
  return m;
}

TEST(FleetCodec, EncodeDecodeRoundTrip) {
  const Message m = sample();
  const std::string p = encode(m);
  EXPECT_EQ(p.rfind(R"({"schema":1,"kind":"transition","fleet":"f","vehicle":"uav1","session":"s1","seq":7,"t_s":12.25,)", 0), 0u) << p;
  const Message d = decode(topic_string({"f", "uav1", Kind::transition}), p);
  EXPECT_EQ(d.kind, Kind::transition);
  EXPECT_EQ(d.vehicle, "uav1");
  EXPECT_EQ(d.session, "s1");
  EXPECT_EQ(d.seq, 7u);
  EXPECT_DOUBLE_EQ(d.t_s, 12.25);
  EXPECT_EQ(d.data, R"({"entered":["scan"],"exited":["transit"]})");
  Message bad = m;
  bad.data = "[1,2]";
  EXPECT_THROW(encode(bad), std::invalid_argument);
}

/// decode() must throw PayloadError naming the topic and what was expected, for every way a payload
/// can be wrong.
TEST(FleetCodec, MalformedPayloadsAreReportedWithWhatWasExpected) {
  const std::string topic = topic_string({"f", "uav1", Kind::transition});
  const std::string good = encode(sample());
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  const std::pair<std::string, std::string> cases[] = {
      {"", "JSON payload"},
      {"{", "JSON payload"},
      {"[1]", "JSON object"},
      {"\xff\xfe", "JSON payload"},
      {replace(R"("schema":1)", R"("schema":2)"), "\"schema\""},
      {replace(R"("schema":1,)", ""), "\"schema\""},
      {replace(R"("kind":"transition")", R"("kind":"state")"), "\"kind\""},
      {replace(R"("vehicle":"uav1")", R"("vehicle":"uav2")"), "\"vehicle\""},
      {replace(R"("fleet":"f")", R"("fleet":7)"), "\"fleet\""},
      {replace(R"("session":"s1")", R"("session":"a/b")"), "\"session\""},
      {replace(R"("seq":7)", R"("seq":0)"), "\"seq\""},
      {replace(R"("seq":7)", R"("seq":-3)"), "\"seq\""},
      {replace(R"("seq":7)", R"("seq":1.5)"), "\"seq\""},
      {replace(R"("t_s":12.25)", R"("t_s":"x")"), "\"t_s\""},
      {replace(R"("data":{"entered":["scan"],"exited":["transit"]})", R"("data":[1])"), "\"data\""},
      {replace(R"(,"data":{"entered":["scan"],"exited":["transit"]})", ""), "\"data\""},
      {std::string(40, '[') + std::string(40, ']'), "nested"},
      {replace(R"("t_s":12.25)", R"("t_s":2e308)"), "double"},  // found by fuzz/fleet: out_of_range escaped
      {std::string(kMaxPayloadBytes + 1, ' '), "256 KiB"},
  };
  for (const auto& [payload, expected] : cases) {
    try {
      decode(topic, payload);
      ADD_FAILURE() << "accepted: " << payload.substr(0, 80);
    } catch (const PayloadError& e) {
      EXPECT_EQ(e.source, topic);
      EXPECT_NE(e.expected.find(expected), std::string::npos) << e.what() << " for " << payload.substr(0, 80);
    }
  }
  EXPECT_THROW(decode("kestrel/v1/f/uav1/nonsense", good), PayloadError);
  EXPECT_THROW(decode("elsewhere", good), PayloadError);
}

TEST(FleetSeenSet, DeliversEachSequenceNumberOnce) {
  SeenSet s(4);
  EXPECT_TRUE(s.insert(3));
  EXPECT_TRUE(s.insert(1));
  EXPECT_FALSE(s.insert(3));
  EXPECT_TRUE(s.insert(2));
  EXPECT_TRUE(s.insert(10));
  EXPECT_TRUE(s.insert(11));  // window of 4: 1 falls out, and everything <= 1 counts as seen
  EXPECT_FALSE(s.insert(1));
  EXPECT_FALSE(s.insert(0));
  EXPECT_FALSE(s.insert(2));
  EXPECT_TRUE(s.insert(5));
}

Message track_message(const std::string& data) {
  Message m = sample();
  m.kind = Kind::track;
  m.data = data;
  return m;
}

TEST(FleetTrack, RoundTripsThroughThePayloadExactly) {
  TrackFix f;
  f.t_s = 12.3;
  f.track_id = "17";
  f.lat_deg = 58.41075182;  // as tracks.csv writes them (8 decimals): the same double must come back
  f.lon_deg = 15.62160549;
  f.cov_ne_m2 = std::array<double, 3>{0.3721, -0.0125, 0.4102};
  const Message sent = track_message(track_data(f));
  const std::string topic = topic_string({sent.fleet, sent.vehicle, sent.kind});
  EXPECT_EQ(topic, "kestrel/v1/f/uav1/track");
  const TrackFix back = decode_track(decode(topic, encode(sent)));
  EXPECT_EQ(back.t_s, f.t_s);
  EXPECT_EQ(back.track_id, "17");
  EXPECT_EQ(back.lat_deg, f.lat_deg);
  EXPECT_EQ(back.lon_deg, f.lon_deg);
  ASSERT_TRUE(back.cov_ne_m2);
  EXPECT_EQ(*back.cov_ne_m2, *f.cov_ne_m2);
  // Without a covariance the field is absent, and stays so.
  f.cov_ne_m2.reset();
  EXPECT_EQ(track_data(f), R"({"t":12.3,"track_id":"17","lat":58.41075182,"lon":15.62160549})");
  EXPECT_FALSE(decode_track(track_message(track_data(f))).cov_ne_m2);
}

TEST(FleetTrack, MalformedTrackDataIsReportedWithWhatWasExpected) {
  const std::pair<const char*, const char*> bad[] = {
      {R"({"track_id":"1","lat":58,"lon":15})", "\"t\": expected a number"},
      {R"({"t":"1","track_id":"1","lat":58,"lon":15})", "\"t\": expected a number"},
      {R"({"t":1,"lat":58,"lon":15})", "\"track_id\": expected a string"},
      {R"({"t":1,"track_id":7,"lat":58,"lon":15})", "\"track_id\": expected a string"},
      {R"({"t":1,"track_id":"","lat":58,"lon":15})", "\"track_id\": expected 1-64 bytes"},
      {R"({"t":1,"track_id":"a,b","lat":58,"lon":15})", "no control character, comma or quote"},
      {R"({"t":1,"track_id":"a\nb","lat":58,"lon":15})", "no control character, comma or quote"},
      {R"({"t":1,"track_id":"1","lat":91,"lon":15})", "\"lat\": expected a number in [-90, 90]"},
      {R"({"t":1,"track_id":"1","lat":58})", "\"lon\": expected a number"},
      {R"({"t":1,"track_id":"1","lat":58,"lon":-181})", "\"lon\": expected a number in [-180, 180]"},
      {R"({"t":1,"track_id":"1","lat":58,"lon":15,"cov_ne_m2":[1,0]})", "\"cov_ne_m2\": expected [nn, ne, ee]"},
      {R"({"t":1,"track_id":"1","lat":58,"lon":15,"cov_ne_m2":[1,"0",1]})", "\"cov_ne_m2\": expected numbers"},
      {R"({"t":1,"track_id":"1","lat":58,"lon":15,"cov_ne_m2":[-1,0,1]})", "nn, ee >= 0"},
  };
  for (const auto& [data, expected] : bad) {
    try {
      decode_track(track_message(data));
      ADD_FAILURE() << "accepted " << data;
    } catch (const PayloadError& e) {
      EXPECT_NE(e.expected.find(expected), std::string::npos) << data << " -> " << e.what();
      EXPECT_NE(std::string(e.what()).find("kestrel/v1/f/uav1/track"), std::string::npos) << e.what();
    }
  }
  Message other = track_message(R"({"t":1,"track_id":"1","lat":58,"lon":15})");
  other.kind = Kind::event;
  EXPECT_THROW(decode_track(other), PayloadError);
  TrackFix nan_time;
  nan_time.t_s = std::numeric_limits<double>::quiet_NaN();
  nan_time.track_id = "1";
  EXPECT_THROW(track_data(nan_time), std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::fleet
