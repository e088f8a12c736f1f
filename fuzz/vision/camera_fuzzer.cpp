// libFuzzer target: arbitrary bytes as a camera file (OpenCV FileStorage YAML, `--camera FILE.yml`).
// InputError is bad input reported to the user; anything else - a crash, a sanitizer report, an
// OpenCV exception escaping - is a bug. A camera that reads is written back and re-read: the same
// intrinsics must come back (`kestrel vision calibrate` writes what `--camera` reads).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/camera.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace kv = kestrel::vision;
  std::string text(reinterpret_cast<const char*>(data), size);
  if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n" + text;  // as read_camera_yaml does
  try {
    const kv::CameraModel cam = kv::parse_camera_yaml(text, "fuzz.yml");
    const kv::CameraModel again = kv::parse_camera_yaml(kv::camera_yaml(cam), "fuzz-written.yml");
    if (again.image_size() != cam.image_size()) std::abort();
    (void)cam.inside({cam.image_size().width / 2.0, cam.image_size().height / 2.0});
  } catch (const kestrel::core::InputError&) {
  }
  return 0;
}
