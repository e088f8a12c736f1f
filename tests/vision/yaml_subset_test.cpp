// The YAML reader behind camera and dictionary files (vision/src/yaml_subset.hpp): what OpenCV's
// FileStorage writes reads back; malformed input is an InputError with line and column, never a hang
// (the inputs below made cv::FileStorage loop for ever, found by vision_camera_fuzzer).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "kestrel/core/input_error.hpp"
#include "yaml_subset.hpp"

namespace kestrel::vision::detail {
namespace {

core::InputError error_of(const std::string& text) {
  try {
    (void)parse_yaml(text, "t.yml");
  } catch (const core::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for: " << text;
  return core::InputError("t.yml", "none");
}

TEST(YamlSubset, ReadsWhatOpenCvWrites) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "name" << "thermal cam: \"A\"";
  fs << "image_width" << 640;
  cv::Mat big(20, 6, CV_64F);
  cv::randu(big, -1e6, 1e6);
  fs << "extrinsics" << big;  // long data wrapped over several lines by OpenCV
  fs << "seq" << "[" << 1 << 2.5 << "x" << "]";
  fs << "nested" << "{" << "a" << 1 << "b" << "{" << "c" << "text" << "}" << "}";
  const std::string text = fs.releaseAndGetString();
  const YamlNode root = parse_yaml(text, "cv.yml");
  ASSERT_TRUE(root.is_map());
  EXPECT_EQ(root.find("name")->text, "thermal cam: \"A\"");
  ASSERT_TRUE(root.find("image_width")->is_int());
  EXPECT_EQ(root.find("image_width")->as_int(), 640);
  const YamlNode* m = root.find("extrinsics");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->tag, "opencv-matrix");
  EXPECT_EQ(m->find("rows")->as_int(), 20);
  ASSERT_EQ(m->find("data")->items.size(), 120u);
  for (int k = 0; k < 120; ++k) EXPECT_DOUBLE_EQ(m->find("data")->items[k].as_number(), big.at<double>(k)) << k;
  const YamlNode* seq = root.find("seq");
  ASSERT_TRUE(seq->is_seq());
  ASSERT_EQ(seq->items.size(), 3u);
  EXPECT_DOUBLE_EQ(seq->items[1].as_number(), 2.5);
  EXPECT_EQ(seq->items[2].text, "x");
  EXPECT_EQ(root.find("nested")->find("b")->find("c")->text, "text");
}

TEST(YamlSubset, BlockAndFlowForms) {
  const YamlNode r = parse_yaml(
      "# ROS camera_info\n---\ncamera_name: 'it''s'\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 2,\n"
      "         0, 1, 3, 0, 0, 1]  # wrapped\nlist:\n- a\n- b: 1\n  c: \"\\u00e9\\n\"\n-\n  - .inf\n  - -.5e-3\n"
      "empty:\nmap: { k: v, n: 1 }\n...\n",
      "ros.yml");
  EXPECT_EQ(r.find("camera_name")->text, "it's");
  EXPECT_EQ(r.find("camera_matrix")->find("data")->items.size(), 9u);
  const YamlNode* l = r.find("list");
  ASSERT_TRUE(l && l->is_seq());
  ASSERT_EQ(l->items.size(), 3u);
  EXPECT_EQ(l->items[0].text, "a");
  EXPECT_EQ(l->items[1].find("c")->text, "\xc3\xa9\n");
  EXPECT_TRUE(std::isinf(l->items[2].items[0].as_number()));
  EXPECT_DOUBLE_EQ(l->items[2].items[1].as_number(), -0.0005);
  EXPECT_EQ(r.find("empty")->kind, YamlNode::Kind::Null);
  EXPECT_EQ(r.find("map")->find("n")->as_int(), 1);
  EXPECT_FALSE(parse_yaml("q: \"12\"\n", "q.yml").find("q")->is_number());  // quoted: text
  EXPECT_FALSE(parse_yaml("q: 1.2.3\n", "q.yml").find("q")->is_number());
  EXPECT_FALSE(parse_yaml("q: 99999999999999999999\n", "q.yml").find("q")->is_int());
}

TEST(YamlSubset, InputsThatHungOpenCvAreErrorsWithTheirLine) {
  // Indentation that returns to a column no mapping started at: cv::FileStorage never returns.
  const auto e = error_of("%YAML:1.0\n   cols: 3\n  ddv-x\nd");
  EXPECT_EQ(e.line, 3);
  EXPECT_NE(e.expected.find("not valid YAML"), std::string::npos);
  EXPECT_EQ(error_of("%YAML:1.0\n%Yh  3\n   cols: 3\n  ddv-x\nd").line, 2);  // the fuzzer's input
  EXPECT_EQ(error_of("a: 1\n   b: 2\n").line, 2);
}

TEST(YamlSubset, MalformedInputNamesWhatWasExpected) {
  EXPECT_NE(error_of("a: [1, 2\n").expected.find("closing ']'"), std::string::npos);
  EXPECT_NE(error_of("a: {x: 1, x: 2}\n").expected.find("'x' appears twice"), std::string::npos);
  EXPECT_NE(error_of("a: 1\na: 2\n").expected.find("'a' appears twice"), std::string::npos);
  EXPECT_NE(error_of("a:\n\tb: 1\n").expected.find("tab"), std::string::npos);
  EXPECT_NE(error_of("a: &x 1\n").expected.find("anchors"), std::string::npos);
  EXPECT_NE(error_of("a: |\n  text\n").expected.find("block scalars"), std::string::npos);
  EXPECT_NE(error_of("a: b: c\n").expected.find("mapping cannot start"), std::string::npos);
  EXPECT_NE(error_of("a: \"open\n").expected.find("closing double quote"), std::string::npos);
  EXPECT_NE(error_of("a: \"\\q\"\n").expected.find("known escape"), std::string::npos);
  EXPECT_NE(error_of(std::string("a: x\0y\n", 7)).expected.find("control character"), std::string::npos);
  EXPECT_NE(error_of("a: 1\n---\nb: 2\n").expected.find("one YAML document"), std::string::npos);
  EXPECT_NE(error_of(": 1\n").expected.find("a key before ':'"), std::string::npos);
  const auto e = error_of("a: 1\nb: [1, 2]] \n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 10);
}

TEST(YamlSubset, NestingAndSizeAreBounded) {
  EXPECT_NE(error_of(std::string(200, '[') + std::string(200, ']')).expected.find("levels of nesting"), std::string::npos);
  std::string deep;
  for (int d = 0; d < 100; ++d) deep += std::string(static_cast<std::size_t>(d), ' ') + "k:\n";
  EXPECT_NE(error_of(deep + std::string(100, ' ') + "v\n").expected.find("levels of nesting"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::vision::detail
