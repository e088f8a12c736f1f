// The detectors: eq. 2.1-2.2 sizing, the thesis pipeline's ellipse filter on drawn blobs, META.csv
// errors, and the learned detector on a held-out HIT-UAV frame (boxes in the frame, calibrated
// scores in (0, 1], people found where the annotation has them).
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/detect_learned.hpp"
#include "kestrel/vision/detect_thesis.hpp"
#include "kestrel/vision/image_io.hpp"

namespace kv = kestrel::vision;

namespace {
const std::string kData = std::string(KESTREL_SOURCE_DIR) + "/tests/vision/data/";
const std::string kHit = std::string(KESTREL_SHARED_DATA) + "/thermal/hit-uav/";
}  // namespace

TEST(Thesis, ProjectedSizeFollowsEquations21And22) {
  // FOV = 2 h tan(alpha/2) = 2 * 100 * tan(22.5 deg) = 82.84 m over 640 px: 1.8 m -> 13.9 px.
  EXPECT_NEAR(kv::projected_size_px(1.8, 100, 45, 640), 1.8 * 640 / (200 * std::tan(M_PI / 8)), 1e-9);
  EXPECT_NEAR(kv::projected_size_px(1.8, 100, 45, 640), 13.91, 0.01);
  EXPECT_NEAR(kv::projected_size_px(1.8, 50, 45, 640), 2 * kv::projected_size_px(1.8, 100, 45, 640), 1e-9);
}

TEST(Thesis, EllipseFilterKeepsBodySizedBlobsAndRejectsOthers) {
  // A dark frame with a body-sized warm ellipse (about 1 m x 2 m at 80 m straight down: 9 x 17 px),
  // a warm square far too big for a person, and a thin warm line (axis ratio 20).
  cv::Mat g(512, 640, CV_8UC1, cv::Scalar(60));
  cv::ellipse(g, cv::Point(100, 100), cv::Size(4, 8), 0, 0, 360, cv::Scalar(200), cv::FILLED);
  cv::rectangle(g, cv::Rect(300, 300, 60, 60), cv::Scalar(200), cv::FILLED);
  cv::line(g, cv::Point(500, 100), cv::Point(540, 100), cv::Scalar(200), 2);
  kv::ThermalFrame f;
  f.grey8 = g;
  // A low contrast threshold, so the square is one region (its rim) rather than four corner blobs.
  kv::ThesisConfig cfg;
  cfg.person_contrast = 28;
  cfg.car_contrast = 22;
  auto det = kv::make_thesis_detector(cfg);
  const auto dets = det->detect(f, kv::FrameMeta{80, 90}, cv::Mat());
  int persons = 0;
  for (const auto& d : dets) {
    if (d.cls != kv::ObjectClass::kPerson) continue;
    ++persons;
    EXPECT_NEAR((d.box.xmin + d.box.xmax) / 2.0, 100, 1.5);
    EXPECT_NEAR((d.box.ymin + d.box.ymax) / 2.0, 100, 1.5);
    EXPECT_GT(d.score, 0);
    EXPECT_LE(d.score, 1);
  }
  EXPECT_EQ(persons, 1);
  // At 8 m the ellipse (0.2 x 0.4 m there) is far too small for a person and the square (2 m) fits.
  const auto near = det->detect(f, kv::FrameMeta{8, 90}, cv::Mat());
  persons = 0;
  for (const auto& d : near) {
    if (d.cls != kv::ObjectClass::kPerson) continue;
    ++persons;
    EXPECT_NEAR((d.box.xmin + d.box.xmax) / 2.0, 329.5, 1.0);
  }
  EXPECT_EQ(persons, 1);
}

TEST(Thesis, RadiometricFramesAreThresholdedInDegrees) {
  kv::ThermalFrame f;
  f.celsius = cv::Mat(512, 640, CV_32FC1, cv::Scalar(12.0f));
  cv::ellipse(f.celsius, cv::Point(200, 200), cv::Size(4, 8), 0, 0, 360, cv::Scalar(33.0f), cv::FILLED);
  cv::ellipse(f.celsius, cv::Point(400, 200), cv::Size(4, 8), 0, 0, 360, cv::Scalar(22.0f), cv::FILLED);  // too cold
  f.celsius.convertTo(f.grey8, CV_8U, 5);
  auto det = kv::make_thesis_detector();
  const auto dets = det->detect(f, kv::FrameMeta{80, 90}, cv::Mat());
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_NEAR((dets[0].box.xmin + dets[0].box.xmax) / 2.0, 200, 1.5);
}

TEST(Meta, ErrorsNameFileLineAndColumn) {
  try {
    kv::read_meta_csv(kData + "meta_bad_tilt.csv");
    FAIL();
  } catch (const kestrel::core::InputError& e) {
    EXPECT_EQ(e.line, 2);
    EXPECT_EQ(e.column, 3);
    EXPECT_NE(std::string(e.what()).find("tilt in (0, 90]"), std::string::npos) << e.what();
  }
  const auto m = kv::read_meta_csv(kData + "hituav_test_meta.csv");
  EXPECT_EQ(m.size(), 18u);
  EXPECT_DOUBLE_EQ(m.at("1_130_30_0_03807.jpg").altitude_m, 130);
  EXPECT_DOUBLE_EQ(m.at("1_130_30_0_03807.jpg").tilt_deg, 30);
}

TEST(Learned, FindsThePeopleOfAHeldOutFrameWithCalibratedScores) {
  auto det = kv::make_learned_detector(kv::LearnedDetectorConfig{std::string(KESTREL_SOURCE_DIR) + "/vision/models"});
  kv::ThermalFrame f;
  f.grey8 = kv::read_image8(kHit + "JPEGImages/1_100_60_0_06307.jpg", true);
  const auto dets = det->detect(f, std::nullopt, cv::Mat());
  // The frame's annotation (VOC XML): 3 persons, 6 parked cars in a row.
  const std::vector<kv::Box> people = {{502, 187, 528, 216}, {155, 342, 174, 363}, {151, 354, 170, 373}};
  const std::vector<kv::Box> parked = {{133, 114, 185, 184}, {189, 114, 250, 188}, {245, 143, 298, 214},
                                       {293, 158, 340, 226}, {330, 169, 382, 238}, {374, 195, 416, 253}};
  auto hits = [&](const std::vector<kv::Box>& truth, kv::ObjectClass cls) {
    int n = 0;
    for (const auto& t : truth)
      for (const auto& d : dets)
        if (d.cls == cls && kv::iou(d.box, t) >= 0.3) {
          ++n;
          break;
        }
    return n;
  };
  int persons = 0, cars = 0;
  for (const auto& d : dets) {
    EXPECT_GT(d.score, 0);
    EXPECT_LE(d.score, 1);
    EXPECT_GE(d.box.xmin, 0);
    EXPECT_LE(d.box.xmax, 639);
    EXPECT_GE(d.box.ymin, 0);
    EXPECT_LE(d.box.ymax, 511);
    EXPECT_LE(d.box.xmin, d.box.xmax);
    persons += d.cls == kv::ObjectClass::kPerson;
    cars += d.cls == kv::ObjectClass::kCar;
  }
  EXPECT_GE(hits(people, kv::ObjectClass::kPerson), 2);
  EXPECT_GE(hits(parked, kv::ObjectClass::kCar), 2);
  EXPECT_LE(persons, 10);  // not a blob detector's twenty-fold excess
  EXPECT_LE(cars, 10);
}

TEST(Learned, AMissingModelIsAnInputError) {
  EXPECT_THROW(kv::make_learned_detector(kData + "no_such_model"), kestrel::core::InputError);
}

TEST(Thesis, HaarConfirmationOnTheColourFrameDropsCandidatesWithNoBodyInIt) {
  // The same body-sized warm blob; with no colour frame it is reported, with a colour frame showing
  // only flat ground (no cascade can fire) it is not confirmed and dropped.
  cv::Mat g(512, 640, CV_8UC1, cv::Scalar(60));
  cv::ellipse(g, cv::Point(200, 150), cv::Size(4, 8), 0, 0, 360, cv::Scalar(200), cv::FILLED);
  kv::ThermalFrame f;
  f.grey8 = g;
  auto det = kv::make_thesis_detector();
  EXPECT_EQ(det->detect(f, kv::FrameMeta{80, 90}, cv::Mat()).size(), 1u);
  const cv::Mat ground(576, 768, CV_8UC3, cv::Scalar(90, 110, 100));  // PAL colour frame
  EXPECT_TRUE(det->detect(f, kv::FrameMeta{80, 90}, ground).empty());
}

namespace {
// Candidates as the thermal camera would give them, in frames of OpenCV's pedestrian video vtest.avi
// (768 x 576, PAL, a campus seen from a first floor; Debian's opencv-doc): the boxes of people
// (annotated by hand for this test, fully visible, 64-90 px tall) and of body-hot things that are no
// person (vans, a car, sunlit road and grass, walls, windows).
struct Candidates {
  int frame;
  std::vector<kv::Box> people, others;
};
const std::vector<Candidates> kVtest = {
    {0,
     {{253, 220, 283, 308}, {500, 155, 530, 232}, {640, 240, 685, 322}},
     {{655, 45, 722, 100}, {735, 55, 767, 95}, {560, 330, 592, 410}, {100, 400, 135, 480}, {340, 60, 372, 112},
      {600, 20, 640, 100}, {20, 300, 55, 380}}},
    {150,
     {{388, 195, 418, 280}, {433, 193, 466, 277}, {588, 228, 630, 318}},
     {{655, 45, 722, 100}, {200, 330, 235, 410}, {520, 250, 555, 330}, {300, 140, 330, 220}, {60, 170, 95, 250}}},
    {300,
     {{187, 158, 218, 234}, {238, 158, 268, 222}, {297, 158, 325, 225}, {312, 210, 345, 298}, {583, 158, 610, 236},
      {617, 160, 645, 232}},
     {{450, 280, 485, 360}, {650, 300, 690, 380}, {100, 230, 135, 300}, {660, 400, 700, 480}}},
};

// A radiometric frame registered with the colour one (same size and axis): 5 C ground with a 33 C
// ellipse inscribed in each box, so every box is a body-temperature, body-sized candidate.
kv::ThermalFrame warm_candidates(cv::Size size, const std::vector<kv::Box>& boxes) {
  kv::ThermalFrame f;
  f.celsius = cv::Mat(size, CV_32FC1, cv::Scalar(5.0));
  for (const kv::Box& b : boxes)
    cv::ellipse(f.celsius, cv::Point((b.xmin + b.xmax) / 2, (b.ymin + b.ymax) / 2),
                cv::Size(b.width() / 2 - 2, b.height() / 2 - 2), 0, 0, 360, cv::Scalar(33.0), cv::FILLED);
  f.celsius.convertTo(f.grey8, CV_8U, 6.0);
  return f;
}
}  // namespace

TEST(Thesis, HaarConfirmationKeepsPeopleAndDropsOtherWarmThingsInARealColourVideo) {
  // Algorithm 1's confirmation step on real colour imagery: every candidate passes the thermal stage
  // (body temperature, eq. 2.1-2.2 size at 20 m); the cascades must then keep most of the people and
  // drop nearly all of the rest. Measured when written: 8 of 12 people kept, 0 of 16 others.
  cv::VideoCapture video(std::string(KESTREL_OPENCV_SAMPLES) + "/vtest.avi");
  ASSERT_TRUE(video.isOpened()) << "vtest.avi: Debian's opencv-doc (scripts/setup.sh installs it)";
  auto det = kv::make_thesis_detector();
  int people = 0, kept = 0, others = 0, confirmed_others = 0, frame_no = 0;
  cv::Mat colour;
  for (const Candidates& c : kVtest) {
    while (frame_no <= c.frame) {
      ASSERT_TRUE(video.read(colour)) << "vtest.avi ended before frame " << c.frame;
      ++frame_no;
    }
    std::vector<kv::Box> all = c.people;
    all.insert(all.end(), c.others.begin(), c.others.end());
    const kv::ThermalFrame thermal = warm_candidates(colour.size(), all);
    // Without the colour frame every candidate is reported: the thermal stage alone cannot tell.
    const auto unconfirmed = det->detect(thermal, kv::FrameMeta{20, 90}, cv::Mat());
    ASSERT_EQ(unconfirmed.size(), all.size()) << "frame " << c.frame;
    const auto dets = det->detect(thermal, kv::FrameMeta{20, 90}, colour);
    auto found = [&](const kv::Box& b) {
      return std::any_of(dets.begin(), dets.end(), [&](const kv::Detection& d) {
        return d.cls == kv::ObjectClass::kPerson && kv::iou(d.box, b) > 0.5;
      });
    };
    for (const kv::Box& b : c.people) people += 1, kept += found(b);
    for (const kv::Box& b : c.others) others += 1, confirmed_others += found(b);
  }
  EXPECT_EQ(people, 12);
  EXPECT_GE(kept, 7) << "people confirmed by the cascades";
  RecordProperty("people_kept", kept);
  RecordProperty("others_confirmed", confirmed_others);
  EXPECT_LE(confirmed_others, 1) << "of " << others << " warm things that are no person";
}

TEST(Thesis, AMissingCascadeFolderIsAnInputError) {
  kv::ThesisConfig cfg;
  cfg.haar_dir = kData + "no_such_folder";
  EXPECT_THROW(kv::make_thesis_detector(cfg), kestrel::core::InputError);
}
