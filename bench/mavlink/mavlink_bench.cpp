// MAVLink codec throughput: encoding a telemetry frame (plain and signed), parsing a stream of mixed
// frames (plain, signed with verification, and with noise between frames), and the CRC alone.
// docs/PERFORMANCE.md has the figures and the command.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "kestrel/mavlink/crc.hpp"
#include "kestrel/mavlink/frame.hpp"
#include "kestrel/mavlink/parser.hpp"

namespace km = kestrel::mavlink;

namespace {

km::msg::GlobalPositionInt position() {
  km::msg::GlobalPositionInt g;
  g.time_boot_ms = 123456, g.lat = 583950000, g.lon = 155780000, g.alt = 30500, g.relative_alt = 30000;
  g.vx = 512, g.vy = -37, g.vz = 4, g.hdg = 9000;
  return g;
}

/// n frames as the vehicle side sends them: positions, attitudes, heartbeats, status texts.
std::vector<std::uint8_t> telemetry_stream(int n, bool sign, bool noise) {
  km::Encoder enc(1, 1);
  if (sign) enc.enable_signing({km::key_from_passphrase("bench"), 0});
  enc.set_time(1767225600.0);
  std::vector<std::uint8_t> out;
  std::mt19937 rng(1);
  km::msg::Attitude att;
  att.roll = 0.01f, att.pitch = -0.02f, att.yaw = 1.5f;
  for (int i = 0; i < n; ++i) {
    switch (i % 4) {
      case 0: enc.encode(position(), out); break;
      case 1: enc.encode(att, out); break;
      case 2: enc.encode(km::msg::Heartbeat{}, out); break;
      default: {
        km::msg::StatusText t;
        t.text = {'m', 'i', 's', 's', 'i', 'o', 'n', ' ', 's', 't', 'a', 'r', 't', 'e', 'd'};
        enc.encode(t, out);
      }
    }
    if (noise)
      for (int k = 0; k < 8; ++k) out.push_back(static_cast<std::uint8_t>(rng()));
  }
  return out;
}

void encode(benchmark::State& state, bool sign) {
  km::Encoder enc(1, 1);
  if (sign) enc.enable_signing({km::key_from_passphrase("bench"), 0});
  const auto g = position();
  std::vector<std::uint8_t> out;
  out.reserve(64);
  for (auto _ : state) {
    out.clear();
    enc.encode(g, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(out.size()));
}
void BM_EncodeGlobalPositionInt(benchmark::State& state) { encode(state, false); }
void BM_EncodeGlobalPositionIntSigned(benchmark::State& state) { encode(state, true); }
BENCHMARK(BM_EncodeGlobalPositionInt);
BENCHMARK(BM_EncodeGlobalPositionIntSigned);

void parse(benchmark::State& state, bool sign, bool noise) {
  const auto bytes = telemetry_stream(1000, sign, noise);
  km::ParserOptions o;
  if (sign) o.key = km::key_from_passphrase("bench"), o.require_signed = true;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    km::Parser p(o);  // a fresh parser: signatures' timestamps start over
    auto on_frame = [&](const km::Frame& f) { frames += f.len; };
    p.feed(bytes.data(), bytes.size(), on_frame);
    p.end_of_input(on_frame);
    benchmark::DoNotOptimize(frames);
    if (p.stats().frames != 1000) state.SkipWithError("frames lost");
  }
  state.SetItemsProcessed(state.iterations() * 1000);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
}
void BM_ParseStream(benchmark::State& state) { parse(state, false, false); }
void BM_ParseStreamSigned(benchmark::State& state) { parse(state, true, false); }
void BM_ParseStreamWithNoise(benchmark::State& state) { parse(state, false, true); }
BENCHMARK(BM_ParseStream);
BENCHMARK(BM_ParseStreamSigned);
BENCHMARK(BM_ParseStreamWithNoise);

void BM_Crc(benchmark::State& state) {
  std::vector<std::uint8_t> buf(255, 0xA5);
  for (auto _ : state) benchmark::DoNotOptimize(km::crc_x25(buf.data(), buf.size()));
  state.SetBytesProcessed(state.iterations() * 255);
}
BENCHMARK(BM_Crc);

}  // namespace

BENCHMARK_MAIN();
