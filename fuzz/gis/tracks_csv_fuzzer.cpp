// libFuzzer target: arbitrary bytes as a tracks CSV. GisError is the expected outcome for bad
// input; rows that parse are formatted back as matched rows.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "kestrel/gis/tracks_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace kestrel::gis;
  try {
    auto obs = parse_tracks_csv(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.csv");
    for (const auto& o : obs) {
      MatchResult m;
      m.t_s = o.t_s;
      m.track_id = o.track_id;
      (void)format_matched_row(m);
    }
  } catch (const GisError&) {
  }
  return 0;
}
