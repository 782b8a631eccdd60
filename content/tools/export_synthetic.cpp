// throng-export-synthetic: frames of the synthetic camera with their head points, as training
// data for a head detector. Every scene draws its camera, floor, light, noise and crowd at
// random from --seed and its index, so the same arguments write the same files.
//
// Writes, under --out:
//   images/SSSSS_FF.png  scene S, frame F of that scene (BGR, 8 bits)
//   heads.csv            image,x,y,diameter_px,visible: one line per person whose head centre
//                        lies in the image (pixels, origin at the top-left pixel's centre);
//                        visible 1 if any pixel of the person shows, 0 if others hide it all
//   frames.csv           image,width,height,camera_height_m,tilt_deg: every frame written, with
//                        or without heads
//   scenes.txt           per scene: its index and the synthetic: options that render it
// With --draw also check/SSSSS_FF.png: the frame with a circle on each head (green where the
// person shows, red where hidden).
// Exit codes: 0 done, 2 bad arguments, 3 a scene could not be rendered or a file written.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;
namespace fs = std::filesystem;

namespace {

struct Options {
  fs::path out;
  int scenes = 200;
  int frames_per_scene = 4;
  int warmup = 30;
  int stride = 15;
  uint64_t seed = 1;
  int width = 640;
  int height = 360;
  double empty_share = 0.05;
  int threads = 0;
  bool draw = false;
};

// Draws from the engine's raw output, not std::uniform_*_distribution, whose results differ
// between standard libraries: the data set must not depend on the compiler.
class Draw {
public:
  Draw(uint64_t seed, int scene) {
    std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                      static_cast<uint32_t>(scene), 0x5e11e5u};
    engine_.seed(seq);
  }
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi) {  // [lo, hi]
    return std::min(hi, lo + static_cast<int>(uniform() * (hi - lo + 1)));
  }
  bool chance(double p) { return uniform() < p; }
  uint64_t bits() { return engine_(); }

private:
  std::mt19937_64 engine_;
};

tv::SyntheticConfig draw_config(Draw& d, const Options& o, bool empty) {
  tv::SyntheticConfig c;
  c.width = o.width;
  c.height = o.height;
  c.frames = o.warmup + static_cast<int64_t>(o.frames_per_scene - 1) * o.stride + 1;
  c.camera_height_m = d.uniform(3, 15);
  // Most cameras of an installation look down or nearly; steep mast views are the minority.
  c.tilt_deg = d.chance(0.6) ? d.uniform(0, 25) : d.uniform(25, 60);
  c.fov_deg = d.uniform(50, 100);
  c.floor = d.chance(0.25) ? tv::SyntheticFloor::Zebra : tv::SyntheticFloor::Random;
  c.shadow = d.uniform(0, 0.6);
  c.shadow_softness = d.uniform(0, 2);
  c.light_elevation_deg = d.uniform(15, 85);
  c.light_azimuth_deg = d.uniform(0, 360);
  c.noise = d.uniform(1, 8);
  if (empty) {
    c.people = 0;
  } else {
    const double k = d.uniform();
    c.people = k < 0.10 ? d.integer(1, 4)
                        : (k < 0.75 ? d.integer(5, 30)
                                    : (k < 0.85 ? d.integer(31, 39) : d.integer(40, 60)));
  }
  c.groups = d.uniform(0, 0.6);
  c.standstill = d.uniform(0, 0.4);
  c.speed = d.uniform(0.9, 1.6);
  c.seed = d.bits();
  return c;
}

// The scene's config; drawn again while out of range, clamped by the source as a last resort.
tv::SyntheticConfig scene_config(const Options& o, int scene) {
  Draw d(o.seed, scene);
  const bool empty = d.chance(o.empty_share);
  tv::SyntheticConfig c = draw_config(d, o, empty);
  for (int tries = 0; tries < 16 && !tv::validate_synthetic_config(c); ++tries)
    c = draw_config(d, o, empty);
  return c;
}

struct SceneOutput {
  std::string heads, frames, options;
  int n_frames = 0, n_heads = 0, n_visible = 0;
  std::string error;
};

void export_scene(const Options& o, int scene, SceneOutput& r) {
  const tv::SyntheticConfig config = scene_config(o, scene);
  const tv::Status valid = tv::validate_synthetic_config(config);
  if (!valid) spdlog::warn("scene {}: {}; clamped", scene, valid.error().message);
  tv::SyntheticSource src(config);
  r.options = src.info().uri;
  const tv::SyntheticConfig& used = src.config();
  int written = 0;
  for (int64_t i = 0; written < o.frames_per_scene; ++i) {
    auto frame = src.next();
    if (!frame) {
      r.error = fmt::format("scene {}: {}", scene, frame.error().message);
      return;
    }
    if (i < o.warmup || (i - o.warmup) % o.stride != 0) continue;
    const std::string name = fmt::format("images/{:05d}_{:02d}.png", scene, written);
    if (!cv::imwrite((o.out / name).string(), frame->image)) {
      r.error = fmt::format("cannot write {}", (o.out / name).string());
      return;
    }
    r.frames += fmt::format("{},{},{},{:.3f},{:.2f}\n", name, used.width, used.height,
                            used.camera_height_m, used.tilt_deg);
    cv::Mat check;
    if (o.draw) check = frame->image.clone();
    for (const tv::GroundTruthPerson& g : src.ground_truth()) {
      const cv::Point2f c = g.head_centre;
      // Pixel p covers [p - 0.5, p + 0.5); no size, no outline: the head is not in front of the
      // camera.
      if (g.head_diameter_px <= 0 ||
          !(c.x >= -0.5f && c.x < static_cast<float>(used.width) - 0.5f && c.y >= -0.5f &&
            c.y < static_cast<float>(used.height) - 0.5f))
        continue;
      r.heads += fmt::format("{},{:.2f},{:.2f},{:.2f},{}\n", name, c.x, c.y, g.head_diameter_px,
                             g.visible ? 1 : 0);
      ++r.n_heads;
      r.n_visible += g.visible ? 1 : 0;
      if (o.draw) {
        const int radius = std::max(1, static_cast<int>(std::lround(g.head_diameter_px / 2)));
        const cv::Scalar colour = g.visible ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
        // Sub-pixel centre: 4 fractional bits, so the circle sits where the point is.
        cv::circle(check,
                   cv::Point(static_cast<int>(std::lround(c.x * 16)),
                             static_cast<int>(std::lround(c.y * 16))),
                   radius * 16, colour, 1, cv::LINE_AA, 4);
      }
    }
    if (o.draw) {
      const std::string check_name = fmt::format("check/{:05d}_{:02d}.png", scene, written);
      if (!cv::imwrite((o.out / check_name).string(), check)) {
        r.error = fmt::format("cannot write {}", (o.out / check_name).string());
        return;
      }
    }
    ++written;
    ++r.n_frames;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Throng: export synthetic camera frames with head points (training data)"};
  Options o;
  std::string out;
  app.add_option("--out", out, "Output directory (created)")->required();
  app.add_option("--scenes", o.scenes, "Scenes, each with its own random camera and crowd")
      ->check(CLI::Range(1, 99999));
  app.add_option("--frames-per-scene", o.frames_per_scene, "Frames written per scene")
      ->check(CLI::Range(1, 99));
  app.add_option("--warmup", o.warmup, "Frames rendered before the first one written")
      ->check(CLI::Range(0, 100000));
  app.add_option("--stride", o.stride, "Frames between two written frames of a scene")
      ->check(CLI::Range(1, 100000));
  app.add_option("--seed", o.seed, "Seed of every scene's draw (same seed, same files)");
  app.add_option("--width", o.width, "Image width, pixels")->check(CLI::Range(16, 8192));
  app.add_option("--height", o.height, "Image height, pixels")->check(CLI::Range(16, 8192));
  app.add_option("--empty-share", o.empty_share, "Fraction of scenes with nobody (negatives)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--threads", o.threads, "Scenes rendered at once (0: one per core)")
      ->check(CLI::Range(0, 256));
  app.add_flag("--draw", o.draw, "Also write check/ images with a circle on each head");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  o.out = out;
  cv::setNumThreads(1);  // the scenes are the parallel work

  std::error_code ec;
  fs::create_directories(o.out / "images", ec);
  if (!ec && o.draw) fs::create_directories(o.out / "check", ec);
  if (ec) {
    spdlog::error("cannot create {}: {}", o.out.string(), ec.message());
    return 3;
  }

  const auto start = std::chrono::steady_clock::now();
  std::vector<SceneOutput> results(static_cast<size_t>(o.scenes));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  const auto worker = [&] {
    for (int s = next++; s < o.scenes && !failed; s = next++) {
      SceneOutput& r = results[static_cast<size_t>(s)];
      export_scene(o, s, r);
      if (!r.error.empty()) failed = true;
    }
  };
  const int threads =
      std::clamp(o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency()),
                 1, o.scenes);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  for (const SceneOutput& r : results) {
    if (!r.error.empty()) {
      spdlog::error("{}", r.error);
      return 3;
    }
  }

  // Written in scene order whatever thread made a scene, so the files are the same every run.
  std::ofstream heads(o.out / "heads.csv"), frames(o.out / "frames.csv"),
      scenes(o.out / "scenes.txt");
  heads << "image,x,y,diameter_px,visible\n";
  frames << "image,width,height,camera_height_m,tilt_deg\n";
  int n_frames = 0, n_heads = 0, n_visible = 0;
  for (size_t s = 0; s < results.size(); ++s) {
    const SceneOutput& r = results[s];
    heads << r.heads;
    frames << r.frames;
    scenes << fmt::format("{:05d} {}\n", s, r.options);
    n_frames += r.n_frames, n_heads += r.n_heads, n_visible += r.n_visible;
  }
  heads.close(), frames.close(), scenes.close();
  if (!heads || !frames || !scenes) {
    spdlog::error("cannot write the CSV files in {}", o.out.string());
    return 3;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%d frames, %d heads (%d of visible people) from %d scenes in %.1f s -> %s\n",
              n_frames, n_heads, n_visible, o.scenes, seconds, o.out.string().c_str());
  return 0;
}
