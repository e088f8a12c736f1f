// Test helper for the independent check against node-mavlink (js/interop.test.js):
//   interop_tool encode OUT.bin [--key PASSPHRASE]   every known message with random field values as
//       Kestrel frames (then all again signed, link id 7, when a key is given); stdout: one JSON line
//       per frame with the values encoded
//   interop_tool decode IN.bin [--key PASSPHRASE] [--datagrams]   parses IN.bin (a byte stream, or
//       datagrams as [u16 LE length][bytes]...) with Kestrel's parser; stdout: one JSON line per frame
//       (header, signature, every field) and a last line {"stats":{...}}
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "kestrel/mavlink/frame.hpp"
#include "kestrel/mavlink/messages_visit.hpp"
#include "kestrel/mavlink/parser.hpp"

namespace km = kestrel::mavlink;
using nlohmann::json;

namespace {

template <class T>
struct is_array : std::false_type {};
template <class T, std::size_t N>
struct is_array<std::array<T, N>> : std::true_type {};

template <class T>
json value_json(const T& v) {
  if constexpr (is_array<T>::value) {
    if constexpr (std::is_same_v<typename T::value_type, char>) {
      std::string s(v.begin(), v.end());
      return s.substr(0, s.find('\0'));
    } else {
      json a = json::array();
      for (const auto& x : v) a.push_back(value_json(x));
      return a;
    }
  } else if constexpr (sizeof(T) == 1 && std::is_integral_v<T>) {
    return static_cast<int>(v);
  } else {
    return v;
  }
}

template <class M>
json fields_json(const M& m) {
  json j = json::object();
  km::msg::visit_fields(m, [&](const char* name, const auto& v) { j[name] = value_json(v); });
  return j;
}

template <class T>
void randomise(T& v, std::mt19937& rng) {
  if constexpr (is_array<T>::value) {
    if constexpr (std::is_same_v<typename T::value_type, char>) {
      v.fill(0);
      const std::size_t n = rng() % (v.size() + 1);
      for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<char>('a' + rng() % 26);
    } else {
      for (auto& x : v) randomise(x, rng);
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    v = static_cast<T>((static_cast<int>(rng() % 200001) - 100000) / 8.0);  // exact in float
  } else if constexpr (sizeof(T) >= 4) {  // within ±2^31: exact as JSON numbers in JavaScript
    v = static_cast<T>(std::is_signed_v<T> ? static_cast<std::int64_t>(rng() % 0xFFFFFFFFu) - 0x7FFFFFFF
                                           : static_cast<std::int64_t>(rng() % 0x7FFFFFFFu));
  } else {
    v = static_cast<T>(rng());
  }
}

std::vector<std::uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

int encode(const std::string& out_path, const std::optional<std::string>& pass) {
  std::mt19937 rng(2026);
  std::vector<std::uint8_t> bytes;
  km::Encoder enc(42, 17);
  enc.set_time(1767225600.0);
  for (int round = 0; round < (pass ? 2 : 1); ++round) {
    if (round == 1) enc.enable_signing({km::key_from_passphrase(*pass), 7});
    for (std::uint32_t id = 0; id < 300; ++id)
      km::msg::with_message(id, [&](auto proto) {
        auto m = proto;
        km::msg::visit_fields(m, [&](const char*, auto& v) { randomise(v, rng); });
        enc.encode(m, bytes);
        std::cout << json{{"msgid", id}, {"signed", round == 1}, {"fields", fields_json(m)}}.dump() << "\n";
      });
  }
  std::ofstream(out_path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return 0;
}

int decode(const std::string& in_path, const std::optional<std::string>& pass, bool datagrams) {
  km::ParserOptions po;
  if (pass) po.key = km::key_from_passphrase(*pass);
  km::Parser parser(po);
  auto on_frame = [](const km::Frame& f) {
    json j{{"msgid", f.msgid}, {"sysid", f.sysid}, {"compid", f.compid}, {"seq", f.seq}, {"version", f.version},
           {"signed", f.signature.has_value()}};
    if (f.signature) j["link_id"] = f.signature->link_id, j["timestamp"] = f.signature->timestamp;
    km::msg::with_message(f.msgid, [&](auto proto) { j["fields"] = fields_json(f.as<decltype(proto)>()); });
    std::cout << j.dump() << "\n";
  };
  const auto bytes = read_file(in_path);
  if (datagrams) {
    for (std::size_t i = 0; i + 2 <= bytes.size();) {
      const std::size_t n = bytes[i] | (bytes[i + 1] << 8);
      i += 2;
      const std::size_t len = std::min(n, bytes.size() - i);
      parser.feed_datagram(bytes.data() + i, len, on_frame);
      i += len;
    }
  } else {
    parser.feed(bytes.data(), bytes.size(), on_frame);
    parser.end_of_input();
  }
  const auto& s = parser.stats();
  std::cout << json{{"stats", {{"frames", s.frames}, {"bad_crc", s.bad_crc}, {"unknown_message", s.unknown_message},
                               {"truncated", s.truncated}, {"malformed", s.malformed}, {"bad_signature", s.bad_signature},
                               {"unsigned_refused", s.unsigned_refused}, {"replayed", s.replayed},
                               {"bytes_skipped", s.bytes_skipped}}}}
                   .dump()
            << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  if (a.size() < 2) {
    std::fprintf(stderr, "usage: interop_tool encode|decode FILE [--key PASSPHRASE] [--datagrams]\n");
    return 2;
  }
  std::optional<std::string> key;
  bool datagrams = false;
  for (std::size_t i = 2; i < a.size(); ++i) {
    if (a[i] == "--key" && i + 1 < a.size()) key = a[++i];
    else if (a[i] == "--datagrams") datagrams = true;
    else return std::fprintf(stderr, "interop_tool: unknown option %s\n", a[i].c_str()), 2;
  }
  if (a[0] == "encode") return encode(a[1], key);
  if (a[0] == "decode") return decode(a[1], key, datagrams);
  std::fprintf(stderr, "interop_tool: unknown mode %s\n", a[0].c_str());
  return 2;
}
