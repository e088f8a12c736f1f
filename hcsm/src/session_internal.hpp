// Private to the session's sources (session.cpp, session_microstep.cpp, session_content.cpp): the
// SCXML event processor's type URI, which the done.invoke events, <send> and <invoke> all name, and
// the test for the spellings of it that <send type> and <invoke type> accept.
#pragma once

#include <string_view>

namespace kestrel::hcsm::detail {

inline constexpr const char* kScxmlType = "http://www.w3.org/TR/scxml/#SCXMLEventProcessor";

inline bool is_scxml_type(std::string_view t) {
  return t.empty() || t == kScxmlType || t == "scxml" || t == "http://www.w3.org/TR/scxml/" ||
         t == "http://www.w3.org/TR/scxml";
}

}  // namespace kestrel::hcsm::detail
