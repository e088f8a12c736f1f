// Radiometric thermal imagery: the FLIR reader against the data's independent extraction (exiftool's
// raw counts as 16-bit PNG and its Planck constants, ../shared/data/thermal/flir-radiometric), the
// Planck conversion against the formula evaluated here, and the temperatures people read at.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "kestrel/vision/image_io.hpp"
#include "kestrel/vision/thermal.hpp"

namespace kv = kestrel::vision;

namespace {

const std::string kDir = std::string(KESTREL_SHARED_DATA) + "/thermal/flir-radiometric/";

struct CsvRow {
  std::string file;
  double r1, b, f, o, r2, emissivity, reflected_c;
};

CsvRow planck_row(const std::string& file) {
  std::ifstream in(kDir + "planck.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    std::string cell;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    if (c.at(0) != file) continue;
    return {c[0], std::stod(c[5]), std::stod(c[6]), std::stod(c[7]), std::stod(c[8]), std::stod(c[9]),
            std::stod(c[10]), std::stod(c[12])};
  }
  ADD_FAILURE() << file << " not in planck.csv";
  return {};
}

// The reference: T = B / ln(R1 / (R2 (S + O)) + F) - 273.15 on exiftool's raw counts.
double reference_c(double s, const CsvRow& k) { return k.b / std::log(k.r1 / (k.r2 * (s + k.o)) + k.f) - 273.15; }

std::string stem(const std::string& f) { return f.substr(0, f.size() - 4); }

}  // namespace

class FlirFrame : public ::testing::TestWithParam<const char*> {};

TEST_P(FlirFrame, RawCountsAndConstantsMatchExiftoolAndTemperaturesTheFormula) {
  const std::string file = GetParam();
  const kv::RadiometricFrame r = kv::read_flir_radiometric(kDir + file);
  const CsvRow k = planck_row(file);
  EXPECT_NEAR(r.constants.r1, k.r1, 1e-3);
  EXPECT_NEAR(r.constants.r2, k.r2, 1e-9);
  EXPECT_NEAR(r.constants.b, k.b, 1e-3);
  EXPECT_NEAR(r.constants.f, k.f, 1e-6);
  EXPECT_NEAR(r.constants.o, k.o, 1e-6);
  EXPECT_NEAR(r.constants.emissivity, k.emissivity, 1e-6);
  EXPECT_NEAR(r.constants.reflected_c, k.reflected_c, 1e-3);

  const cv::Mat ref_raw = kv::read_png16(kDir + "raw16/" + stem(file) + ".raw16.png");
  ASSERT_EQ(r.raw16.size(), ref_raw.size());
  EXPECT_EQ(cv::norm(r.raw16, ref_raw, cv::NORM_INF), 0.0) << "raw counts differ from exiftool's";

  const cv::Mat t = kv::raw_to_celsius(r.raw16, r.constants);
  double worst = 0;
  for (int y = 0; y < t.rows; ++y)
    for (int x = 0; x < t.cols; ++x)
      worst = std::max(worst, std::abs(t.at<float>(y, x) - reference_c(ref_raw.at<std::uint16_t>(y, x), k)));
  EXPECT_LT(worst, 0.5) << "worst difference from the Planck conversion of the raw data, C";
  EXPECT_LT(worst, 0.01);
}

INSTANTIATE_TEST_SUITE_P(AllFive, FlirFrame,
                         ::testing::Values("Infrared_image_of_people_in_the_laboratory.jpg", "Man_in_water_-_IR_image.jpg",
                                           "IR_moving_car.jpg", "IR_moving_mercedes.jpg", "Thermographie_de_rue.jpg"));

TEST(Thermal, ClothedPeoplePeakNear34NotAt37) {
  const kv::ThermalFrame f = kv::read_thermal(kDir + "Infrared_image_of_people_in_the_laboratory.jpg");
  ASSERT_TRUE(f.radiometric());
  double lo, hi;
  cv::minMaxLoc(f.celsius, &lo, &hi);
  EXPECT_NEAR(hi, 33.9, 0.3);
  EXPECT_NEAR(lo, 18.6, 0.3);
  EXPECT_EQ(f.grey8.size(), f.celsius.size());
  // The man in water and the winter cars are far colder.
  cv::minMaxLoc(kv::read_thermal(kDir + "Man_in_water_-_IR_image.jpg").celsius, &lo, &hi);
  EXPECT_NEAR(hi, 26.5, 0.3);
  cv::minMaxLoc(kv::read_thermal(kDir + "IR_moving_car.jpg").celsius, &lo, &hi);
  EXPECT_NEAR(hi, 15.3, 0.3);
}

TEST(Thermal, PlanckRoundTripAndEmissivityRaisesTemperature) {
  kv::PlanckConstants k;
  k.r1 = 14985.9296875; k.r2 = 0.0112832169979811; k.b = 1398.1; k.f = 1; k.o = -6233;
  for (double c : {-20.0, 0.0, 20.0, 34.0, 80.0}) EXPECT_NEAR(kv::planck_celsius(kv::planck_raw(c, k), k), c, 1e-9);
  k.emissivity = 0.95;
  k.reflected_c = 20;
  cv::Mat raw(1, 1, CV_16UC1, cv::Scalar(std::round(kv::planck_raw(34.0, k))));
  const float apparent = kv::raw_to_celsius(raw, k, false).at<float>(0, 0);
  const float corrected = kv::raw_to_celsius(raw, k, true).at<float>(0, 0);
  EXPECT_NEAR(apparent, 34.0, 0.05);
  EXPECT_GT(corrected, apparent + 0.3);  // a grey body at 34 C apparent is warmer than 34 C
  EXPECT_TRUE(std::isnan(kv::planck_celsius(0, k)));  // S + O <= 0: outside the calibration
}

TEST(Thermal, HitUavFramesAreRelative8Bit) {
  const kv::ThermalFrame f =
      kv::read_thermal(std::string(KESTREL_SHARED_DATA) + "/thermal/hit-uav/JPEGImages/0_60_70_0_06614.jpg");
  EXPECT_FALSE(f.radiometric());
  EXPECT_EQ(f.grey8.type(), CV_8UC1);
  EXPECT_EQ(f.grey8.cols, 640);
  EXPECT_EQ(f.grey8.rows, 512);
}

TEST(Thermal, NotAFlirJpegIsRefusedByTheRadiometricReader) {
  try {
    kv::read_flir_radiometric(std::string(KESTREL_SHARED_DATA) + "/thermal/hit-uav/JPEGImages/0_60_70_0_06614.jpg");
    FAIL() << "no exception";
  } catch (const kv::ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("FFF container"), std::string::npos) << e.what();
  }
}
