// The internal event record: the W3C `_event` fields.
#pragma once

#include <string>

#include "kestrel/hcsm/value.hpp"

namespace kestrel::hcsm::detail {

enum class EventType : uint8_t { Platform, Internal, External };

struct EventRec {
  std::string name;
  EventType type = EventType::External;
  std::string sendid, origin, invokeid;
  const char* origintype = "";  // a static string: no allocation per event
  Value data;
};

inline const char* to_string(EventType t) {
  switch (t) {
    case EventType::Platform: return "platform";
    case EventType::Internal: return "internal";
    case EventType::External: return "external";
  }
  return "external";
}

}  // namespace kestrel::hcsm::detail
