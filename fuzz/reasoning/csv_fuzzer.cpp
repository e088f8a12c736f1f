// Fuzzes the tracks and matched-positions CSV readers.
#include <cstdint>
#include <string>

#include "kestrel/reasoning/csv_input.hpp"

using namespace kestrel::reasoning;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  for (bool strict : {false, true}) {
    try {
      parse_track_rows("t,track_id,lat,lon\n" + text, "f", strict);
    } catch (const CsvError&) {
    }
    try {
      parse_track_rows(text, "f", strict);
    } catch (const CsvError&) {
    }
    try {
      parse_matched_rows("t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p,crossing_id\n" + text, "f", strict);
    } catch (const CsvError&) {
    }
  }
  return 0;
}
