// Loader validation: every kind of bad document is a LoadError with file:line:col, never a crash.
#include <gtest/gtest.h>

#include "kestrel/hcsm/chart.hpp"

using namespace kestrel::hcsm;

namespace {

std::string error_of(const std::string& body, const std::string& attrs = "") {
  std::string xml = "<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" version=\"1.0\"" + attrs + ">\n" + body + "\n</scxml>";
  try {
    load_chart_text(xml, "t.scxml");
  } catch (const LoadError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(HcsmLoader, AcceptsAValidChartAndListsStates) {
  auto c = load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" name="n">
    <state id="a"><state id="a1"/><history id="h" type="deep"><transition target="a1"/></history></state>
    <parallel id="p"><state id="r1"/><state id="r2"/></parallel><final id="f"/></scxml>)", "ok.scxml");
  EXPECT_EQ(c->name(), "n");
  EXPECT_EQ(c->datamodel(), "ecmascript") << "the default datamodel";
  EXPECT_EQ(c->state_ids(), (std::vector<std::string>{"a", "a1", "h", "p", "r1", "r2", "f"}));
}

TEST(HcsmLoader, ReportsXmlSyntaxWithPosition) {
  std::string e = error_of("<state id=\"a\">");
  EXPECT_NE(e.find("t.scxml:"), std::string::npos) << e;
  EXPECT_NE(e.find("XML:"), std::string::npos) << e;
}

TEST(HcsmLoader, RejectsStructuralMistakes) {
  EXPECT_NE(error_of("<state id=\"a\"/><state id=\"a\"/>").find("t.scxml:2:"), std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"/><state id=\"a\"/>").find("duplicate state id 'a'"), std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"><transition target=\"zz\"/></state>").find("no state with id 'zz'"),
            std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\" initial=\"b\"/><state id=\"b\"/>").find("atomic state has no initial"),
            std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\" initial=\"b\"><state id=\"c\"/></state><state id=\"b\"/>")
                .find("is not a descendant"), std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"><bogus/></state>").find("<bogus> is not allowed inside <state>"),
            std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\" colour=\"red\"/>").find("no attribute 'colour'"), std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"><state id=\"b\"/><history id=\"h\"><transition target=\"x\"/></history></state>"
                     "<state id=\"x\"/>").find("must be a descendant of the history's parent"), std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"><transition type=\"sideways\"/></state>").find("internal' or 'external"),
            std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"><onentry><send/></onentry></state>").find("needs event"), std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"/>", " datamodel=\"lua\"").find("unsupported datamodel"), std::string::npos);
  EXPECT_NE(error_of("<parallel id=\"p\"><state id=\"a\"><state id=\"a1\"/><state id=\"a2\"/></state></parallel>"
                     "<state id=\"z\"><transition target=\"a1 a2\"/></state>").find("cannot be active together"),
            std::string::npos);
  EXPECT_NE(error_of("").find("at least one state"), std::string::npos);
  EXPECT_NE(error_of("<state id=\"a\"><state id=\"b\"/><history id=\"h\"/></state>").find("needs one <transition>"),
            std::string::npos);  // found by hcsm_loader_fuzzer
}

TEST(HcsmLoader, RootMustBeScxmlInItsNamespace) {
  try {
    load_chart_text("<statechart/>", "root.scxml");
    FAIL();
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file, "root.scxml");
    EXPECT_EQ(e.line, 1);
  }
}

TEST(HcsmLoader, LintFindsUnreachableStatesAndDeadTransitions) {
  auto c = load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0">
  <state id="a"><transition event="go" target="b"/><transition event="go.fast" target="c"/></state>
  <state id="b"/><state id="c"/><state id="island"/></scxml>)", "lint.scxml");
  auto w = c->lint();
  ASSERT_EQ(w.size(), 2u);  // island unreachable; go.fast shadowed by go
  std::string all;
  for (auto& x : w) all += x.message + "\n";
  EXPECT_NE(all.find("'island' is unreachable"), std::string::npos) << all;
  EXPECT_NE(all.find("can never fire"), std::string::npos) << all;
}
