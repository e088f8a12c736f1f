// What markers.cpp, markers_dict.cpp and the marker renderer share: a dictionary's backends.
#pragma once

#include <opencv2/aruco/dictionary.hpp>

#include "kestrel/vision/markers.hpp"

struct apriltag_family;

namespace kestrel::vision::detail {

struct DictionaryImpl {
  cv::Ptr<cv::aruco::Dictionary> aruco;       ///< always set (AprilTag families too: for drawing)
  apriltag_family* family = nullptr;          ///< AprilTag families: libapriltag's, for detection
  void (*destroy)(apriltag_family*) = nullptr;
  DictionaryImpl() = default;
  DictionaryImpl(const DictionaryImpl&) = delete;
  DictionaryImpl& operator=(const DictionaryImpl&) = delete;
  ~DictionaryImpl() {
    if (family && destroy) destroy(family);
  }
};

}  // namespace kestrel::vision::detail
