// The scene's "cameras" (docs/scenes.md, "Cameras"). Each camera gets a name, its own or its
// place in the list, and the names are unique: operators find a camera by it (relearn-background
// NAME) and metrics label it. A duplicate names both places, and says so when the clash is a
// default name, which moves when a camera is added before it.

#include <string>
#include <utility>
#include <vector>

#include "scene_json.hpp"
#include "throng/scene/camera_name.hpp"

namespace throng::scene::detail {

std::vector<sim::CameraDesc> parse_cameras(const json& j, const std::string& path) {
  if (!j.is_array()) fail(path, "must be an array of cameras");
  // Where each camera's name came from: its "name", or its place in the list (the default).
  struct NameSource {
    std::string path;
    bool defaulted = false;
  };
  std::vector<sim::CameraDesc> cameras;
  std::vector<NameSource> sources;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string item = join(path, i);
    const Object cam(j[i], item, {"name", "source", "file", "config"});
    sim::CameraDesc desc;
    NameSource from{item, true};
    if (const json* n = cam.find("name")) {
      from = {cam.path("name"), false};
      desc.name = read_string(*n, from.path);
      if (!is_camera_name(desc.name)) {
        fail(from.path, "must be " + std::string(kCameraNameRule) + ", got " + quote(desc.name));
      }
    } else {
      desc.name = default_camera_name(i);
    }
    for (size_t k = 0; k < sources.size(); ++k) {
      if (cameras[k].name != desc.name) continue;
      const std::string other =
          sources[k].defaulted ? sources[k].path + " by default" : sources[k].path;
      if (from.defaulted) {
        fail(item, "its default name " + quote(desc.name) + " is taken (" + other +
                       "); give this camera a \"name\"");
      }
      fail(from.path, "duplicate camera name " + quote(desc.name) + " (also " + other + ")");
    }
    desc.source = read_string(cam.required("source"), cam.path("source"));
    if (desc.source.empty()) fail(cam.path("source"), "must not be empty");
    if (const json* f = cam.find("file")) desc.camera_file = read_string(*f, cam.path("file"));
    if (const json* c = cam.find("config"))
      desc.vision_config = read_string(*c, cam.path("config"));
    cameras.push_back(std::move(desc));
    sources.push_back(std::move(from));
  }
  return cameras;
}

}  // namespace throng::scene::detail
