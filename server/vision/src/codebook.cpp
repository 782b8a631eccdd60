// Codebook model (codebook.hpp): data layout, the per-row kernels and the frame-level logic.
//
// Layout of one codebook (M, H or A) with S slots over n pixels:
//
//   data: [slot 0: B | G | R | Imin | Imax | F | Q | Lambda | P][slot 1: ...]...
//          each field a plane of n uint16, pixel i at index i of every plane
//
//   B, G, R   mean colour, 8.8 fixed point (channel * 256)
//   Imin/Imax smallest / largest matched squared brightness, / 4 (fits 16 bits: 3*255^2/4)
//   F         hit count, saturating; 0 = empty slot (slots are kept compact: empties last)
//   Q, P      last / first access, frame index mod 2^16 (ages are differences mod 2^16; the
//             row sweep and the aux cycle drop words long before an age could wrap)
//   Lambda    maximum negative run length (frames not matched), saturating
//   Rmin/Rmax squared brightness range (/ 4) matched in the current aux cycle (Rmax 0: none):
//             the auxiliary codebook's view of a pixel the word still matches (see aux_end_row)
//
// Per frame, for each row of a band: a branch-free pass over slot 0 of M (vectorised by GCC:
// 14 bytes of model per pixel in, the same out), then a scalar pass over the pixels it did
// not match (other slots of M, the cache H, the auxiliary codebook A).
#include "throng/vision/codebook.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

#include "codebook_frame.hpp"
#include "codebook_gpu.hpp"
#include "throng/gpu/compute.hpp"

namespace throng::vision {

const char* to_string(CodebookBackend backend) {
  return backend == CodebookBackend::Gpu ? "gpu" : "cpu";
}

std::optional<CodebookBackend> parse_codebook_backend(std::string_view name) {
  if (name == "cpu") return CodebookBackend::Cpu;
  if (name == "gpu") return CodebookBackend::Gpu;
  return std::nullopt;
}

float colour_distortion_sq(cv::Vec3f x, cv::Vec3f v) {
  const float x2 = x.dot(x);
  const float v2 = v.dot(v);
  if (v2 <= 0) return x2;
  const float p = x.dot(v);
  return std::max(0.0f, x2 - p * p / v2);
}

bool brightness_in_bounds(float brightness, float i_min, float i_max, float alpha, float beta) {
  const float lo = alpha * i_max;
  const float hi = std::min(beta * i_max, i_min / alpha);
  return lo <= brightness && brightness <= hi;
}

namespace {

enum Field : int { kB, kG, kR, kImin, kImax, kF, kQ, kLambda, kP, kRmin, kRmax, kFields };
constexpr uint16_t kMaxU16 = std::numeric_limits<uint16_t>::max();
constexpr int kSweepPeriod = 1024;  // frames between two stale-word sweeps of one row
constexpr uint16_t kSwapAge = 2;    // a word matched behind one unused for this long moves up

// Interleaved = false: one plane per field (M, whose slot 0 the vector kernel reads);
// true: the fields of a word together, 22 bytes (H and A, touched only for foreground pixels:
// one cache line per word instead of nine).
template <bool Interleaved>
struct BookT {
  int slots = 0;
  size_t n = 0;
  std::vector<uint16_t> data;

  void init(int s, size_t pixels) {
    slots = s;
    n = pixels;
    data.assign(static_cast<size_t>(s) * kFields * pixels, 0);
  }
  [[nodiscard]] size_t index(int slot, int field, size_t i) const {
    if constexpr (Interleaved)
      return (static_cast<size_t>(slot) * n + i) * kFields + static_cast<size_t>(field);
    else
      return (static_cast<size_t>(slot) * kFields + static_cast<size_t>(field)) * n + i;
  }
  uint16_t* plane(int slot, int field) {
    static_assert(!Interleaved);
    return data.data() + index(slot, field, 0);
  }
  uint16_t& at(int slot, int field, size_t i) { return data[index(slot, field, i)]; }
  [[nodiscard]] uint16_t at(int slot, int field, size_t i) const {
    return data[index(slot, field, i)];
  }
  [[nodiscard]] int count(size_t i) const {
    int k = 0;
    while (k < slots && at(k, kF, i) != 0) ++k;
    return k;
  }
  void clear_slot(int k, size_t i) {
    for (int f = 0; f < kFields; ++f) at(k, f, i) = 0;
  }
  void swap_slots(int a, int b, size_t i) {
    for (int f = 0; f < kFields; ++f) std::swap(at(a, f, i), at(b, f, i));
  }
  void remove(int k, size_t i) {
    for (int s = k; s + 1 < slots; ++s)
      for (int f = 0; f < kFields; ++f) at(s, f, i) = at(s + 1, f, i);
    clear_slot(slots - 1, i);
  }
};
using PlaneBook = BookT<false>;
using WordBook = BookT<true>;

template <class Src, class Dst>
void copy_word(const Src& src, int ks, Dst& dst, int kd, size_t i) {
  for (int f = 0; f < kFields; ++f) dst.at(kd, f, i) = src.at(ks, f, i);
}

struct Pixel {
  float b, g, r, x2;
  uint16_t q_lo, q_hi;  // x2 / 4 rounded down / up
};

inline Pixel make_pixel(const uint8_t* p) {
  Pixel x{};
  x.b = p[0];
  x.g = p[1];
  x.r = p[2];
  x.x2 = x.b * x.b + x.g * x.g + x.r * x.r;
  x.q_lo = static_cast<uint16_t>(x.x2 * 0.25f);
  x.q_hi = static_cast<uint16_t>(x.x2 * 0.25f + 0.75f);
  return x;
}

inline uint16_t age(uint16_t now, uint16_t then) {
  return static_cast<uint16_t>(now - then);
}
template <class B>
inline uint16_t gap_of(const B& bk, int k, size_t i, uint16_t now) {
  // Longest run without a match, counting the current one (frames since the last access).
  const uint16_t since = static_cast<uint16_t>(std::max(0, age(now, bk.at(k, kQ, i)) - 1));
  return std::max(bk.at(k, kLambda, i), since);
}

// Constants of the match test, squared forms (codebook.hpp).
struct MatchConsts {
  float a2, b2, inv_a2, dark2, eps1_sq, eps2_sq;
  int weight_cap;
};

template <class B>
inline bool matches(const B& bk, int k, size_t i, const Pixel& x, float eps_sq,
                    const MatchConsts& c) {
  constexpr float kInv256 = 1.0f / 256.0f;
  const float vb = bk.at(k, kB, i) * kInv256;
  const float vg = bk.at(k, kG, i) * kInv256;
  const float vr = bk.at(k, kR, i) * kInv256;
  const float v2 = vb * vb + vg * vg + vr * vr;
  const float dot = x.b * vb + x.g * vg + x.r * vr;
  const float imin4 = bk.at(k, kImin, i) * 4.0f;
  const float imax4 = bk.at(k, kImax, i) * 4.0f;
  const float hi = std::max(std::min(c.b2 * imax4, imin4 * c.inv_a2), imax4 + c.dark2);
  const float lo = std::min(c.a2 * imax4, imin4 - c.dark2);
  // A black word (v2 = 0): colour distortion is |x|^2 (colour_distortion_sq), as if v2 were 1
  // and the projection 0; the select keeps the kernels' loops branch-free.
  const float v2s = v2 > 0 ? v2 : 1.0f;
  const float dots = v2 > 0 ? dot : 0.0f;
  return x.x2 * v2s - dots * dots <= eps_sq * v2s && x.x2 >= lo && x.x2 <= hi;
}

[[gnu::noinline]] void deinterleave(const uint8_t* __restrict p, uint8_t* __restrict b,
                                    uint8_t* __restrict g, uint8_t* __restrict r, int w) {
  for (int i = 0; i < w; ++i) {
    b[i] = p[3 * i];
    g[i] = p[3 * i + 1];
    r[i] = p[3 * i + 2];
  }
}

struct SlotPlanes {
  uint16_t *b, *g, *r, *imin, *imax, *f, *q, *rmin, *rmax;
};

// The match test of matches() on planar rows, for slot 0 of every pixel of a row; with the
// update of the matched words. Written branch-free (selects, no early exits) for GCC's
// vectoriser; the same float operations as matches()/update() so both paths agree.
// (The planes are separate restrict parameters and the kernels are not inlined: GCC 12 does
// not vectorise this loop once it is inlined into the row loop, nor with restrict locals.)
[[gnu::noinline]] void slot0_update_kernel(
    const uint8_t* __restrict cb, const uint8_t* __restrict cg, const uint8_t* __restrict cr,
    uint16_t* __restrict pb, uint16_t* __restrict pg, uint16_t* __restrict pr,
    uint16_t* __restrict pmin, uint16_t* __restrict pmax, uint16_t* __restrict pf,
    uint16_t* __restrict pq, uint16_t* __restrict prmin, uint16_t* __restrict prmax,
    uint8_t* __restrict out, int w, uint16_t now, const MatchConsts& c) {
  const float a2 = c.a2, b2 = c.b2, ia2 = c.inv_a2, d2 = c.dark2, e2 = c.eps2_sq;
  const int cap = c.weight_cap;
  constexpr float kInv256 = 1.0f / 256.0f;
  for (int i = 0; i < w; ++i) {
    const float xb = cb[i], xg = cg[i], xr = cr[i];
    const float x2 = xb * xb + xg * xg + xr * xr;
    const float ub = pb[i], ug = pg[i], ur = pr[i];  // 8.8 fixed point
    const float vb = ub * kInv256, vg = ug * kInv256, vr = ur * kInv256;
    const float v2 = vb * vb + vg * vg + vr * vr;
    const float dot = xb * vb + xg * vg + xr * vr;
    const float v2s = v2 > 0 ? v2 : 1.0f;  // a black word: see matches()
    const float dots = v2 > 0 ? dot : 0.0f;
    const float imin4 = static_cast<float>(pmin[i]) * 4.0f;
    const float imax4 = static_cast<float>(pmax[i]) * 4.0f;
    const float hi = std::max(std::min(b2 * imax4, imin4 * ia2), imax4 + d2);
    const float lo = std::min(a2 * imax4, imin4 - d2);
    const int f = pf[i];
    const bool match = (f != 0) & (x2 * v2s - dots * dots <= e2 * v2s) & (x2 >= lo) & (x2 <= hi);
    out[i] = match ? 0 : 255;
    const float wt = 1.0f / static_cast<float>(std::min(f + 1, cap));
    const float nb = ub + (xb * 256.0f - ub) * wt + 0.5f;
    const float ng = ug + (xg * 256.0f - ug) * wt + 0.5f;
    const float nr = ur + (xr * 256.0f - ur) * wt + 0.5f;
    const int qlo = static_cast<int>(x2 * 0.25f);
    const int qhi = static_cast<int>(x2 * 0.25f + 0.75f);
    const int omin = pmin[i], omax = pmax[i], ormin = prmin[i], ormax = prmax[i];
    pb[i] = static_cast<uint16_t>(match ? static_cast<int>(nb) : static_cast<int>(ub));
    pg[i] = static_cast<uint16_t>(match ? static_cast<int>(ng) : static_cast<int>(ug));
    pr[i] = static_cast<uint16_t>(match ? static_cast<int>(nr) : static_cast<int>(ur));
    pmin[i] = static_cast<uint16_t>(match ? std::min(omin, qlo) : omin);
    pmax[i] = static_cast<uint16_t>(match ? std::max(omax, qhi) : omax);
    pf[i] = static_cast<uint16_t>(match ? std::min(f + 1, 65535) : f);
    pq[i] = match ? now : pq[i];
    prmin[i] = static_cast<uint16_t>(match ? std::min(ormin, qlo) : ormin);
    prmax[i] = static_cast<uint16_t>(match ? std::max(ormax, qhi) : ormax);
  }
}

inline void slot0_update(const uint8_t* cb, const uint8_t* cg, const uint8_t* cr, SlotPlanes sp,
                         uint8_t* out, int w, uint16_t now, const MatchConsts& c) {
  slot0_update_kernel(cb, cg, cr, sp.b, sp.g, sp.r, sp.imin, sp.imax, sp.f, sp.q, sp.rmin, sp.rmax,
                      out, w, now, c);
}

[[gnu::noinline]] void slot0_classify(const uint8_t* __restrict cb, const uint8_t* __restrict cg,
                                      const uint8_t* __restrict cr, SlotPlanes sp,
                                      uint8_t* __restrict out, int w, const MatchConsts& c) {
  const float a2 = c.a2, b2 = c.b2, ia2 = c.inv_a2, d2 = c.dark2, e2 = c.eps2_sq;
  constexpr float kInv256 = 1.0f / 256.0f;
  for (int i = 0; i < w; ++i) {
    const float xb = cb[i], xg = cg[i], xr = cr[i];
    const float x2 = xb * xb + xg * xg + xr * xr;
    const float vb = sp.b[i] * kInv256, vg = sp.g[i] * kInv256, vr = sp.r[i] * kInv256;
    const float v2 = vb * vb + vg * vg + vr * vr;
    const float dot = xb * vb + xg * vg + xr * vr;
    const float v2s = v2 > 0 ? v2 : 1.0f;  // a black word: see matches()
    const float dots = v2 > 0 ? dot : 0.0f;
    const float imin4 = static_cast<float>(sp.imin[i]) * 4.0f;
    const float imax4 = static_cast<float>(sp.imax[i]) * 4.0f;
    const float hi = std::max(std::min(b2 * imax4, imin4 * ia2), imax4 + d2);
    const float lo = std::min(a2 * imax4, imin4 - d2);
    const bool match =
        (sp.f[i] != 0) & (x2 * v2s - dots * dots <= e2 * v2s) & (x2 >= lo) & (x2 <= hi);
    out[i] = match ? 0 : 255;
  }
}

inline uint16_t blend(uint16_t v, float x, float w) {
  const float nv = static_cast<float>(v) + (x * 256.0f - static_cast<float>(v)) * w;
  return static_cast<uint16_t>(std::clamp(nv + 0.5f, 0.0f, 65535.0f));
}

// Kim's update of a matched word (mean, brightness bounds, frequency, run length, access).
template <class B>
inline void update(B& bk, int k, size_t i, const Pixel& x, uint16_t now, int weight_cap) {
  const uint16_t f = bk.at(k, kF, i);
  const float w = 1.0f / static_cast<float>(std::min(f + 1, weight_cap));
  bk.at(k, kB, i) = blend(bk.at(k, kB, i), x.b, w);
  bk.at(k, kG, i) = blend(bk.at(k, kG, i), x.g, w);
  bk.at(k, kR, i) = blend(bk.at(k, kR, i), x.r, w);
  bk.at(k, kImin, i) = std::min(bk.at(k, kImin, i), x.q_lo);
  bk.at(k, kImax, i) = std::max(bk.at(k, kImax, i), x.q_hi);
  bk.at(k, kF, i) = static_cast<uint16_t>(std::min<int>(f + 1, kMaxU16));
  bk.at(k, kLambda, i) = gap_of(bk, k, i, now);
  bk.at(k, kQ, i) = now;
  bk.at(k, kRmin, i) = std::min(bk.at(k, kRmin, i), x.q_lo);
  bk.at(k, kRmax, i) = std::max(bk.at(k, kRmax, i), x.q_hi);
}

template <class B>
inline void set_word(B& bk, int k, size_t i, const Pixel& x, uint16_t now, uint16_t lambda) {
  bk.at(k, kB, i) = static_cast<uint16_t>(x.b * 256.0f);
  bk.at(k, kG, i) = static_cast<uint16_t>(x.g * 256.0f);
  bk.at(k, kR, i) = static_cast<uint16_t>(x.r * 256.0f);
  bk.at(k, kImin, i) = x.q_lo;
  bk.at(k, kImax, i) = x.q_hi;
  bk.at(k, kF, i) = 1;
  bk.at(k, kQ, i) = now;
  bk.at(k, kP, i) = now;
  bk.at(k, kLambda, i) = lambda;
  bk.at(k, kRmin, i) = x.q_lo;
  bk.at(k, kRmax, i) = x.q_hi;
}

// Slot for a new word: the first empty one, else the one longest without a match.
template <class B>
inline int victim(const B& bk, size_t i, uint16_t now) {
  int best = 0;
  uint16_t best_age = 0;
  for (int k = 0; k < bk.slots; ++k) {
    if (bk.at(k, kF, i) == 0) return k;
    const uint16_t a = age(now, bk.at(k, kQ, i));
    if (a >= best_age) {
      best_age = a;
      best = k;
    }
  }
  return best;
}

// Does an existing M word already cover word `ka` of `src` (its mean colour, eps1)?
template <class Src>
bool covered(const PlaneBook& m, const Src& src, int ka, size_t i, const MatchConsts& c) {
  constexpr float kInv256 = 1.0f / 256.0f;
  Pixel x{};
  x.b = src.at(ka, kB, i) * kInv256;
  x.g = src.at(ka, kG, i) * kInv256;
  x.r = src.at(ka, kR, i) * kInv256;
  x.x2 = x.b * x.b + x.g * x.g + x.r * x.r;
  for (int k = 0; k < m.slots && m.at(k, kF, i) != 0; ++k)
    if (matches(m, k, i, x, c.eps1_sq, c)) return true;
  return false;
}

// Moves word `ks` of `src` into M at pixel i (replacing M's least recently used word when full).
template <class Src>
void insert_into_main(PlaneBook& m, const Src& src, int ks, size_t i, uint16_t now) {
  const int k = victim(m, i, now);
  copy_word(src, ks, m, k, i);
  m.at(k, kLambda, i) = 0;
}

// A tiny fixed pool: run(n, f) calls f(0..n-1), f(0) on the caller; returns when all are done.
class BandPool {
public:
  explicit BandPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { loop(t); });
  }
  ~BandPool() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    start_.notify_all();
    for (auto& w : workers_) w.join();
  }
  BandPool(const BandPool&) = delete;
  BandPool& operator=(const BandPool&) = delete;

  [[nodiscard]] int size() const { return static_cast<int>(workers_.size()) + 1; }

  void run(const std::function<void(int)>& job) {
    if (workers_.empty()) {
      job(0);
      return;
    }
    {
      std::lock_guard lock(mu_);
      job_ = &job;
      pending_ = static_cast<int>(workers_.size());
      ++generation_;
    }
    start_.notify_all();
    job(0);
    std::unique_lock lock(mu_);
    done_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
  }

private:
  void loop(int index) {
    uint64_t seen = 0;
    for (;;) {
      const std::function<void(int)>* job = nullptr;
      {
        std::unique_lock lock(mu_);
        start_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        job = job_;
      }
      (*job)(index);
      std::lock_guard lock(mu_);
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable start_, done_;
  const std::function<void(int)>* job_ = nullptr;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
};

struct BandCounts {
  int64_t unmatched = 0, promoted = 0, deleted = 0, merged = 0, refreshed = 0, words = 0;
};

}  // namespace

namespace {

// Fits, per channel, gain(x, y) = c0 + c1 x + c2 y + c3 x^2 + c4 x y + c5 y^2 (x, y in [-1, 1]
// over the cell grid) to cur / model, weighting cells by the model's brightness (dark cells'
// ratios are mostly noise), then refits without cells whose residual exceeds 3 robust standard
// deviations (1.4826 MAD), three times. Writes the fitted surface at every cell.
void fit_gain_surface(const cv::Mat& cur, const cv::Mat& model, cv::Mat& gain) {
  const int w = cur.cols, hgt = cur.rows, n = w * hgt;
  std::vector<std::array<double, 6>> basis(static_cast<size_t>(n));
  for (int y = 0; y < hgt; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = w > 1 ? 2.0 * x / (w - 1) - 1.0 : 0.0;
      const double v = hgt > 1 ? 2.0 * y / (hgt - 1) - 1.0 : 0.0;
      basis[static_cast<size_t>(y * w + x)] = {1.0, u, v, u * u, u * v, v * v};
    }
  }
  const int terms = (w >= 4 && hgt >= 4) ? 6 : 1;
  for (int ch = 0; ch < 3; ++ch) {
    std::vector<double> ratio(static_cast<size_t>(n)), weight(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const double m = model.at<cv::Vec3b>(i / w, i % w)[ch];
      const double c = cur.at<cv::Vec3b>(i / w, i % w)[ch];
      ratio[static_cast<size_t>(i)] = c / std::max(m, 1.0);
      weight[static_cast<size_t>(i)] = m >= 8.0 ? m : 0.0;
    }
    std::array<double, 6> coef{1.0, 0, 0, 0, 0, 0};
    std::vector<char> keep(static_cast<size_t>(n), 1);
    for (int iter = 0; iter < 4; ++iter) {
      cv::Mat ata = cv::Mat::zeros(terms, terms, CV_64F), atb = cv::Mat::zeros(terms, 1, CV_64F);
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        if (!keep[i] || weight[i] <= 0) continue;
        for (int r = 0; r < terms; ++r) {
          atb.at<double>(r) += weight[i] * basis[i][static_cast<size_t>(r)] * ratio[i];
          for (int c = 0; c < terms; ++c)
            ata.at<double>(r, c) +=
                weight[i] * basis[i][static_cast<size_t>(r)] * basis[i][static_cast<size_t>(c)];
        }
      }
      cv::Mat sol;
      if (!cv::solve(ata, atb, sol, cv::DECOMP_SVD)) break;
      for (int r = 0; r < terms; ++r) coef[static_cast<size_t>(r)] = sol.at<double>(r);
      std::vector<double> res;
      res.reserve(static_cast<size_t>(n));
      auto eval = [&](size_t i) {
        double g = 0;
        for (int r = 0; r < terms; ++r)
          g += coef[static_cast<size_t>(r)] * basis[i][static_cast<size_t>(r)];
        return g;
      };
      for (size_t i = 0; i < static_cast<size_t>(n); ++i)
        if (weight[i] > 0) res.push_back(std::abs(ratio[i] - eval(i)));
      if (res.empty()) break;
      std::nth_element(res.begin(), res.begin() + static_cast<std::ptrdiff_t>(res.size() / 2),
                       res.end());
      const double limit = std::max(3.0 * 1.4826 * res[res.size() / 2], 0.02);
      for (size_t i = 0; i < static_cast<size_t>(n); ++i)
        keep[i] = std::abs(ratio[i] - eval(i)) <= limit;
    }
    for (int i = 0; i < n; ++i) {
      double g = 0;
      for (int r = 0; r < terms; ++r)
        g += coef[static_cast<size_t>(r)] * basis[static_cast<size_t>(i)][static_cast<size_t>(r)];
      gain.at<cv::Vec3f>(i / w, i % w)[ch] = static_cast<float>(std::clamp(g, 0.02, 50.0));
    }
  }
}

}  // namespace

cv::Mat detail::gain_field(const cv::Mat& bgr, const cv::Mat& model, int gain_cell) {
  const cv::Size size = bgr.size();
  const cv::Size cells(std::max(1, size.width / gain_cell), std::max(1, size.height / gain_cell));
  cv::Mat cur_s, mod_s;
  cv::resize(bgr, cur_s, cells, 0, 0, cv::INTER_AREA);
  cv::resize(model, mod_s, cells, 0, 0, cv::INTER_AREA);
  cv::Mat gain_s(cells, CV_32FC3);
  fit_gain_surface(cur_s, mod_s, gain_s);
  cv::Mat gain;
  cv::resize(gain_s, gain, size, 0, 0, cv::INTER_LINEAR);
  return gain;
}

struct CodebookModel::Impl {
  cv::Size size;
  CodebookParams p;
  MatchConsts c{};
  size_t n = 0;
  PlaneBook m;
  WordBook h, a;
  cv::Mat prev;  // previous frame (CV_8UC3), for the motion test
  CodebookStats st;
  detail::FrameSchedule schedule;
  std::unique_ptr<BandPool> pool;
  std::vector<int> band_rows;  // band b covers rows [band_rows[b], band_rows[b + 1])

  Impl(cv::Size s, const CodebookParams& params, int threads) : size(s), p(params) {
    n = static_cast<size_t>(s.width) * static_cast<size_t>(s.height);
    c.a2 = p.alpha * p.alpha;
    c.b2 = p.beta * p.beta;
    c.inv_a2 = 1.0f / c.a2;
    c.dark2 = p.dark_margin * p.dark_margin;
    c.eps1_sq = p.eps1 * p.eps1;
    c.eps2_sq = p.eps2 * p.eps2;
    c.weight_cap = p.mean_max_weight;
    if (p.training_max_gap <= 0) p.training_max_gap = std::max(1, p.training_frames / 2);
    m.init(p.max_codewords, n);
    h.init(std::max(p.cache_codewords, 0), p.cache_codewords > 0 ? n : 0);
    a.init(std::max(p.aux_codewords, 0), p.aux_codewords > 0 ? n : 0);
    threads = std::clamp(threads, 1, std::min(64, std::max(1, s.height)));
    pool = std::make_unique<BandPool>(threads);
    for (int b = 0; b <= threads; ++b) band_rows.push_back(s.height * b / threads);
  }

  template <class F>
  BandCounts for_bands(F&& per_row) {
    const int bands = pool->size();
    std::vector<BandCounts> counts(static_cast<size_t>(bands));
    const std::function<void(int)> job = [&](int b) {
      for (int y = band_rows[b]; y < band_rows[b + 1]; ++y) per_row(y, counts[b]);
    };
    pool->run(job);
    BandCounts total;
    for (const auto& bc : counts) {
      total.unmatched += bc.unmatched;
      total.promoted += bc.promoted;
      total.deleted += bc.deleted;
      total.merged += bc.merged;
      total.refreshed += bc.refreshed;
      total.words += bc.words;
    }
    return total;
  }

  // ---- training (Kim 2005, training over N frames) -------------------------------------
  void train_row(const cv::Mat& bgr, int y, uint16_t now) {
    const uint8_t* row = bgr.ptr<uint8_t>(y);
    const size_t base = static_cast<size_t>(y) * static_cast<size_t>(size.width);
    for (int xcol = 0; xcol < size.width; ++xcol) {
      const size_t i = base + static_cast<size_t>(xcol);
      const Pixel x = make_pixel(row + 3 * xcol);
      int k = 0;
      for (; k < m.slots && m.at(k, kF, i) != 0; ++k)
        if (matches(m, k, i, x, c.eps1_sq, c)) break;
      if (k < m.slots && m.at(k, kF, i) != 0) {
        update(m, k, i, x, now, c.weight_cap);
      } else {
        // New word; its negative run so far is every training frame before this one.
        int slot = k < m.slots ? k : victim_by_gap(i, now);
        set_word(m, slot, i, x, now, static_cast<uint16_t>(std::min<int64_t>(st.frames, kMaxU16)));
      }
    }
  }

  int victim_by_gap(size_t i, uint16_t now) const {
    int best = 0;
    uint16_t worst = 0;
    for (int k = 0; k < m.slots; ++k) {
      const uint16_t g = gap_of(m, k, i, now);
      if (g >= worst) {
        worst = g;
        best = k;
      }
    }
    return best;
  }

  // End of training: wrap the run length around (lambda = max(lambda, N - q + p - 1)), drop
  // words with lambda > T_M, order the rest by frequency (slot 0 = most frequent).
  void finish_training_row(int y, BandCounts& bc) {
    const auto big_n = static_cast<uint16_t>(p.training_frames);
    const uint16_t first = static_cast<uint16_t>(st.frames + 1 - p.training_frames);
    const size_t base = static_cast<size_t>(y) * static_cast<size_t>(size.width);
    const int min_hits = detail::training_min_hits(p);
    for (int xcol = 0; xcol < size.width; ++xcol) {
      const size_t i = base + static_cast<size_t>(xcol);
      int top = -1;  // the most frequent word (the first of equals)
      for (int k = 0; k < m.slots; ++k)
        if (m.at(k, kF, i) != 0 && (top < 0 || m.at(k, kF, i) > m.at(top, kF, i))) top = k;
      for (int k = m.slots - 1; k >= 0; --k) {
        if (m.at(k, kF, i) == 0) continue;
        // times relative to the first training frame
        const int q = age(m.at(k, kQ, i), first);
        const int pp = age(m.at(k, kP, i), first);
        const int wrapped = std::max<int>(m.at(k, kLambda, i), big_n - q + pp - 1);
        if (wrapped > p.training_max_gap || (k != top && m.at(k, kF, i) < min_hits))
          m.remove(k, i);
        else
          m.at(k, kLambda, i) = static_cast<uint16_t>(wrapped);
      }
      const int cnt = m.count(i);
      for (int k = 1; k < cnt; ++k)
        for (int j = k; j > 0 && m.at(j, kF, i) > m.at(j - 1, kF, i); --j)
          m.swap_slots(j, j - 1, i);
      bc.words += cnt;
    }
  }

  // ---- detection ------------------------------------------------------------------------
  // Largest per-channel frame difference over the 3x3 neighbourhood is below the threshold.
  bool still(const cv::Mat& cur, int y, int xcol) const {
    const int thr = p.motion_threshold;
    for (int yy = std::max(0, y - 1); yy <= std::min(size.height - 1, y + 1); ++yy) {
      const uint8_t* a0 = cur.ptr<uint8_t>(yy);
      const uint8_t* b0 = prev.ptr<uint8_t>(yy);
      for (int xx = std::max(0, xcol - 1); xx <= std::min(size.width - 1, xcol + 1); ++xx)
        for (int ch = 0; ch < 3; ++ch)
          if (std::abs(int{a0[3 * xx + ch]} - int{b0[3 * xx + ch]}) >= thr) return false;
    }
    return true;
  }

  // Slot 0 of M for one row, branch-free so that GCC vectorises it. out[x] = 0 when slot 0
  // matched (and, with Update, was updated), else 255.
  template <bool Update>
  void slot0_row(const uint8_t* px, size_t base, uint8_t* out, uint16_t now) {
    thread_local std::vector<uint8_t> planar;
    const auto w = static_cast<size_t>(size.width);
    planar.resize(3 * w);
    deinterleave(px, planar.data(), planar.data() + w, planar.data() + 2 * w, size.width);
    SlotPlanes sp{m.plane(0, kB) + base,    m.plane(0, kG) + base,    m.plane(0, kR) + base,
                  m.plane(0, kImin) + base, m.plane(0, kImax) + base, m.plane(0, kF) + base,
                  m.plane(0, kQ) + base,    m.plane(0, kRmin) + base, m.plane(0, kRmax) + base};
    if constexpr (Update)
      slot0_update(planar.data(), planar.data() + w, planar.data() + 2 * w, sp, out, size.width,
                   now, c);
    else
      slot0_classify(planar.data(), planar.data() + w, planar.data() + 2 * w, sp, out, size.width,
                     c);
  }

  // The pixels slot 0 did not match: other M slots, then the cache and the auxiliary codebook.
  template <bool Update>
  void slow_row(const cv::Mat& bgr, const cv::Mat& protect, int y, uint8_t* out, uint16_t now,
                BandCounts& bc) {
    const uint8_t* row = bgr.ptr<uint8_t>(y);
    const uint8_t* prot = protect.empty() ? nullptr : protect.ptr<uint8_t>(y);
    const size_t base = static_cast<size_t>(y) * static_cast<size_t>(size.width);
    for (int xcol = 0; xcol < size.width; ++xcol) {
      // Skip 8 background pixels at a time (most of a row).
      while (xcol + 8 <= size.width) {
        uint64_t word;
        std::memcpy(&word, out + xcol, sizeof word);
        if (word != 0) break;
        xcol += 8;
      }
      if (xcol >= size.width) break;
      if (out[xcol] == 0) continue;
      const size_t i = base + static_cast<size_t>(xcol);
      const Pixel x = make_pixel(row + 3 * xcol);
      bool hit = false;
      for (int k = 1; k < m.slots && m.at(k, kF, i) != 0; ++k) {
        if (!matches(m, k, i, x, c.eps2_sq, c)) continue;
        hit = true;
        if (Update) {
          update(m, k, i, x, now, c.weight_cap);
          if (age(now, m.at(k - 1, kQ, i)) >= kSwapAge) m.swap_slots(k, k - 1, i);
        }
        break;
      }
      if (hit) {
        out[xcol] = 0;
        continue;
      }
      ++bc.unmatched;
      if (!Update) continue;
      const bool protected_px = prot != nullptr && prot[xcol] != 0;
      if (protected_px) continue;
      // Both learners take still pixels only: what moves would be dropped from the cache after
      // T_H anyway, and skipping it halves the cost of a walking crowd's pixels.
      if ((h.slots > 0 || a.slots > 0) && still(bgr, y, xcol)) {
        if (h.slots > 0) cache_pixel(i, x, now, bc);
        if (a.slots > 0) aux_pixel(i, x, now);
      }
    }
  }

  // Kim's cache H: drop transient words (gap > T_H), update or add, promote after T_add.
  void cache_pixel(size_t i, const Pixel& x, uint16_t now, BandCounts& bc) {
    for (int k = h.slots - 1; k >= 0; --k)
      if (h.at(k, kF, i) != 0 && gap_of(h, k, i, now) > p.cache_drop_frames) h.remove(k, i);
    int k = 0;
    for (; k < h.slots && h.at(k, kF, i) != 0; ++k)
      if (matches(h, k, i, x, c.eps2_sq, c)) break;
    if (k < h.slots && h.at(k, kF, i) != 0) {
      update(h, k, i, x, now, c.weight_cap);
      if (h.at(k, kF, i) >= p.cache_add_frames) {
        insert_into_main(m, h, k, i, now);
        h.remove(k, i);
        ++bc.promoted;
      }
    } else {
      set_word(h, victim(h, i, now), i, x, now, 0);
    }
  }

  // The seed's auxiliary codebook: learn a still, unprotected pixel (eps1, as in training).
  void aux_pixel(size_t i, const Pixel& x, uint16_t now) {
    int k = 0;
    for (; k < a.slots && a.at(k, kF, i) != 0; ++k)
      if (matches(a, k, i, x, c.eps1_sq, c)) break;
    if (k < a.slots && a.at(k, kF, i) != 0)
      update(a, k, i, x, now, c.weight_cap);
    else
      set_word(a, victim(a, i, now), i, x, now, 0);
  }

  // One row's share of the stale-word sweep (keeps every age far from wrapping mod 2^16).
  void sweep_row(int y, uint16_t now, BandCounts& bc) {
    const size_t base = static_cast<size_t>(y) * static_cast<size_t>(size.width);
    for (int xcol = 0; xcol < size.width; ++xcol) {
      const size_t i = base + static_cast<size_t>(xcol);
      for (int k = m.slots - 1; k >= 0; --k)
        if (m.at(k, kF, i) != 0 && age(now, m.at(k, kQ, i)) > p.delete_frames) {
          m.remove(k, i);
          ++bc.deleted;
        }
      for (int k = h.slots - 1; k >= 0; --k)
        if (h.at(k, kF, i) != 0 && gap_of(h, k, i, now) > p.cache_drop_frames) h.remove(k, i);
    }
  }

  // End of an aux cycle: drop spurious words, merge consistent ones into M.
  void aux_end_row(int y, uint16_t now, int min_hits, BandCounts& bc) {
    const size_t base = static_cast<size_t>(y) * static_cast<size_t>(size.width);
    for (int xcol = 0; xcol < size.width; ++xcol) {
      const size_t i = base + static_cast<size_t>(xcol);
      for (int k = a.slots - 1; k >= 0; --k) {
        if (a.at(k, kF, i) == 0) continue;
        if (gap_of(a, k, i, now) > p.aux_max_gap) {
          a.remove(k, i);
        } else if (a.at(k, kF, i) >= min_hits) {
          if (!covered(m, a, k, i, c)) {
            insert_into_main(m, a, k, i, now);
            ++bc.merged;
          }
          a.remove(k, i);
        }
      }
      // Words of M matched this cycle take the brightness range of the cycle: Kim's Imin/Imax
      // only ever widen, so without this a light dimming below alpha * (brightest ever seen)
      // would turn the whole floor to foreground at once.
      const int cnt = m.count(i);
      for (int k = 0; k < cnt; ++k) {
        if (m.at(k, kRmax, i) != 0) {
          m.at(k, kImin, i) = m.at(k, kRmin, i);
          m.at(k, kImax, i) = m.at(k, kRmax, i);
          ++bc.refreshed;
        }
        m.at(k, kRmin, i) = kMaxU16;
        m.at(k, kRmax, i) = 0;
      }
      bc.words += cnt;
    }
  }

  void run_detection(const cv::Mat& bgr, const cv::Mat& protect, cv::Mat& mask, bool update_model,
                     BandCounts& total) {
    const auto now = static_cast<uint16_t>(st.frames);
    const int sweep_phase = static_cast<int>(st.frames % kSweepPeriod);
    total = for_bands([&](int y, BandCounts& bc) {
      uint8_t* out = mask.ptr<uint8_t>(y);
      const size_t base = static_cast<size_t>(y) * static_cast<size_t>(size.width);
      if (update_model) {
        slot0_row<true>(bgr.ptr<uint8_t>(y), base, out, now);
        slow_row<true>(bgr, protect, y, out, now, bc);
        if (y % kSweepPeriod == sweep_phase) sweep_row(y, now, bc);
      } else {
        slot0_row<false>(bgr.ptr<uint8_t>(y), base, out, now);
        slow_row<false>(bgr, protect, y, out, now, bc);
      }
    });
  }

  // Global change, first response: rescale every M word by the per-channel gain between the
  // frame and the model's slot-0 background. The gain is a smooth surface (quadratic in x, y)
  // fitted to cell averages by least squares with outlier trimming: people, however many stand
  // together, are outliers of the fit, where a local median would take a crowded corner's
  // colours for the light's.
  void compensate_gain(const cv::Mat& bgr) {
    const cv::Mat gain = detail::gain_field(bgr, background(), p.gain_cell);
    for (int y = 0; y < size.height; ++y) {
      const auto* g = gain.ptr<cv::Vec3f>(y);
      for (int xcol = 0; xcol < size.width; ++xcol) {
        const size_t i =
            static_cast<size_t>(y) * static_cast<size_t>(size.width) + static_cast<size_t>(xcol);
        for (int k = 0; k < m.slots && m.at(k, kF, i) != 0; ++k) {
          float before = 0, after = 0;
          for (int ch = 0; ch < 3; ++ch) {
            const float v = m.at(k, kB + ch, i);
            const float nv = std::clamp(v * g[xcol][ch], 0.0f, 65280.0f);
            before += v * v;
            after += nv * nv;
            m.at(k, kB + ch, i) = static_cast<uint16_t>(nv + 0.5f);
          }
          const float r =
              before > 0
                  ? after / before
                  : (g[xcol][0] * g[xcol][0] + g[xcol][1] * g[xcol][1] + g[xcol][2] * g[xcol][2]) /
                        3.0f;
          for (int fld : {kImin, kImax}) {
            const float nv = std::clamp(m.at(k, fld, i) * r, 0.0f, 65535.0f);
            m.at(k, fld, i) = static_cast<uint16_t>(nv + 0.5f);
          }
          m.at(k, kRmin, i) = kMaxU16;
          m.at(k, kRmax, i) = 0;
        }
      }
    }
  }

  // Global change, second response (the first did not bring the mask back): the current frame
  // becomes the model, one word per pixel.
  void relearn(const cv::Mat& bgr) {
    std::fill(m.data.begin(), m.data.end(), uint16_t{0});
    const auto now = static_cast<uint16_t>(st.frames);
    for (int y = 0; y < size.height; ++y) {
      const uint8_t* row = bgr.ptr<uint8_t>(y);
      for (int xcol = 0; xcol < size.width; ++xcol) {
        const size_t i =
            static_cast<size_t>(y) * static_cast<size_t>(size.width) + static_cast<size_t>(xcol);
        set_word(m, 0, i, make_pixel(row + 3 * xcol), now, 0);
      }
    }
  }

  cv::Mat background() const {
    cv::Mat img(size, CV_8UC3, cv::Scalar::all(0));
    for (int y = 0; y < size.height; ++y) {
      auto* row = img.ptr<uint8_t>(y);
      for (int xcol = 0; xcol < size.width; ++xcol) {
        const size_t i =
            static_cast<size_t>(y) * static_cast<size_t>(size.width) + static_cast<size_t>(xcol);
        for (int ch = 0; ch < 3; ++ch)
          row[3 * xcol + ch] = static_cast<uint8_t>((m.at(0, kB + ch, i) + 128) >> 8);
      }
    }
    return img;
  }

  void apply(const cv::Mat& bgr, cv::Mat& mask, const cv::Mat& protect) {
    mask.create(size, CV_8UC1);
    if (prev.empty()) prev = bgr.clone();
    const auto now = static_cast<uint16_t>(st.frames);
    if (st.training) {
      for_bands([&](int y, BandCounts&) { train_row(bgr, y, now); });
      mask.setTo(0);
      st.foreground_pixels = 0;
      st.foreground_fraction = 0;
      if (st.frames + 1 >= p.training_frames) {
        const BandCounts bc = for_bands([&](int y, BandCounts& b) { finish_training_row(y, b); });
        st.training = false;
        st.mean_codewords = static_cast<double>(bc.words) / static_cast<double>(n);
        schedule.training_done(st);
      }
      bgr.copyTo(prev);
      ++st.frames;
      return;
    }

    BandCounts bc;
    run_detection(bgr, protect, mask, true, bc);
    st.cache_promoted += bc.promoted;
    st.deleted += bc.deleted;

    // Global illumination change (seed 003).
    const auto total = static_cast<int64_t>(n);
    if (const auto change = schedule.global_change(p, bc.unmatched, total, st);
        change != detail::FrameSchedule::Change::None) {
      if (change == detail::FrameSchedule::Change::Relearn)
        relearn(bgr);
      else
        compensate_gain(bgr);
      if (h.slots > 0) std::fill(h.data.begin(), h.data.end(), uint16_t{0});
      if (a.slots > 0) std::fill(a.data.begin(), a.data.end(), uint16_t{0});
      BandCounts again_bc;
      run_detection(bgr, protect, mask, false, again_bc);  // the mask of this frame, re-adapted
      bc.unmatched = again_bc.unmatched;
    }

    // Auxiliary codebook cycle: the regular one, or the short one after a global change.
    if (const int hits = schedule.aux_cycle_hits(p, st); hits > 0) {
      const BandCounts ab = for_bands([&](int y, BandCounts& b) { aux_end_row(y, now, hits, b); });
      st.aux_merged += ab.merged;
      st.aux_refreshed += ab.refreshed;
      st.mean_codewords = static_cast<double>(ab.words) / static_cast<double>(n);
    }
    schedule.end_frame(bc.unmatched, total, st);
    bgr.copyTo(prev);
    ++st.frames;
  }
};

namespace {
std::string check(bool ok, const char* what) {
  return ok ? std::string{} : std::string(what);
}
}  // namespace

Status CodebookModel::validate(const CodebookParams& p, cv::Size size) {
  const std::string problems[] = {
      check(size.width > 0 && size.height > 0 && size.area() <= (1 << 26),
            "image size must be positive and at most 2^26 pixels"),
      check(p.alpha > 0 && p.alpha < 1, "alpha must be in (0, 1)"),
      check(p.beta >= 1 && p.beta <= 4 && p.beta < 1 / p.alpha, "beta must be in [1, 1/alpha)"),
      check(p.dark_margin >= 0 && p.dark_margin <= 64, "dark_margin must be in [0, 64]"),
      check(p.eps1 > 0 && p.eps1 <= 64 && p.eps2 > 0 && p.eps2 <= 64,
            "eps1 and eps2 must be in (0, 64]"),
      check(p.training_frames >= 1 && p.training_frames <= 30000,
            "training_frames must be in [1, 30000]"),
      check(p.training_max_gap >= 0 && p.training_max_gap <= 30000,
            "training_max_gap must be in [0, 30000]"),
      check(p.training_min_share >= 0 && p.training_min_share <= 1,
            "training_min_share must be in [0, 1]"),
      check(p.max_codewords >= 1 && p.max_codewords <= 8, "max_codewords must be in [1, 8]"),
      check(p.cache_codewords >= 0 && p.cache_codewords <= 4, "cache_codewords must be in [0, 4]"),
      check(p.aux_codewords >= 0 && p.aux_codewords <= 4, "aux_codewords must be in [0, 4]"),
      check(p.cache_add_frames >= 1 && p.cache_add_frames <= 60000 && p.cache_drop_frames >= 1 &&
                p.cache_drop_frames <= 60000 && p.delete_frames >= 1 && p.delete_frames <= 60000,
            "cache_add_frames, cache_drop_frames and delete_frames must be in [1, 60000]"),
      check(p.cache_add_frames > p.cache_drop_frames,
            "cache_add_frames must exceed cache_drop_frames"),
      check(p.aux_period >= 2 && p.aux_period <= 30000, "aux_period must be in [2, 30000]"),
      check(p.aux_max_gap >= 0 && p.aux_max_gap <= 30000, "aux_max_gap must be in [0, 30000]"),
      check(p.aux_min_hits >= 1, "aux_min_hits must be at least 1"),
      check(p.motion_threshold >= 1 && p.motion_threshold <= 255,
            "motion_threshold must be in [1, 255]"),
      check(p.mean_max_weight >= 2 && p.mean_max_weight <= 4096,
            "mean_max_weight must be in [2, 4096]"),
      check(p.global_fraction > 0 && p.global_fraction <= 1, "global_fraction must be in (0, 1]"),
      check(p.global_count_change >= 0 && p.global_count_change <= 1,
            "global_count_change must be in [0, 1]"),
      check(p.gain_cell >= 4 && p.gain_cell <= 128, "gain_cell must be in [4, 128]"),
      check(p.readapt_frames >= 2 && p.readapt_frames <= 600, "readapt_frames must be in [2, 600]"),
      check(p.readapt_min_hits >= 1 && p.readapt_min_hits <= p.readapt_frames,
            "readapt_min_hits must be in [1, readapt_frames]"),
  };
  for (const auto& s : problems)
    if (!s.empty()) return Error{ErrorCode::BadInput, "codebook: " + s};
  return Ok{};
}

CodebookModel::CodebookModel(cv::Size size, CodebookParams params, int threads) {
  if (auto ok = validate(params, size); !ok) throw std::invalid_argument(ok.error().message);
  threads_ = threads;
  std::string gpu_failure;
  if (params.backend == CodebookBackend::Gpu) {
    try {
      gpu_ = std::make_unique<CodebookGpu>(size, params);
      backend_info_ = "gpu: " + gpu_->device();
      return;
    } catch (const gpu::GpuError& e) {
      gpu_failure = e.what();
      spdlog::warn("codebook: the GPU backend is unavailable ({}); the CPU model runs instead",
                   gpu_failure);
    }
  }
  impl_ = std::make_unique<Impl>(size, params, threads);
  impl_->p.backend = CodebookBackend::Cpu;
  backend_info_ = "cpu, " + std::to_string(impl_->pool->size()) + " thread" +
                  (impl_->pool->size() == 1 ? "" : "s");
  if (!gpu_failure.empty()) backend_info_ += " (gpu unavailable: " + gpu_failure + ")";
}

CodebookModel::~CodebookModel() = default;
CodebookModel::CodebookModel(CodebookModel&&) noexcept = default;
CodebookModel& CodebookModel::operator=(CodebookModel&&) noexcept = default;

Status CodebookModel::apply(const cv::Mat& bgr, cv::Mat& fg_mask, const cv::Mat& protect) {
  const cv::Size s = size();
  if (bgr.type() != CV_8UC3)
    return Error{ErrorCode::BadFrame,
                 "codebook: frame must be CV_8UC3 (BGR), got type " + std::to_string(bgr.type())};
  if (bgr.size() != s)
    return Error{ErrorCode::BadFrame, "codebook: frame is " + std::to_string(bgr.cols) + "x" +
                                          std::to_string(bgr.rows) + ", the model is " +
                                          std::to_string(s.width) + "x" + std::to_string(s.height)};
  if (!protect.empty() && (protect.type() != CV_8UC1 || protect.size() != s))
    return Error{ErrorCode::BadInput,
                 "codebook: protect mask must be empty or CV_8UC1 of the "
                 "frame's size"};
  // Rows are addressed with ptr(); a non-continuous ROI is fine, but the output must not alias.
  if (fg_mask.data != nullptr && fg_mask.data == bgr.data)
    return Error{ErrorCode::BadInput, "codebook: fg_mask aliases the frame"};
  if (gpu_) {
    try {
      gpu_->apply(bgr, fg_mask, protect);
      return Ok{};
    } catch (const gpu::GpuError& e) {  // a lost context or a driver error mid-stream
      const int64_t frame = gpu_->stats().frames;
      CodebookParams p = gpu_->params();
      p.backend = CodebookBackend::Cpu;
      gpu_.reset();
      impl_ = std::make_unique<Impl>(s, p, threads_);
      backend_info_ = "cpu, " + std::to_string(impl_->pool->size()) + " thread" +
                      (impl_->pool->size() == 1 ? "" : "s") + " (gpu failed at frame " +
                      std::to_string(frame) + ": " + e.what() + ")";
      spdlog::error(
          "codebook: the GPU failed at frame {} ({}); the CPU model takes over and "
          "trains afresh",
          frame, e.what());
    }
  }
  impl_->apply(bgr, fg_mask, protect);
  return Ok{};
}

const CodebookStats& CodebookModel::stats() const {
  return gpu_ ? gpu_->stats() : impl_->st;
}
const CodebookParams& CodebookModel::params() const {
  return gpu_ ? gpu_->params() : impl_->p;
}
cv::Size CodebookModel::size() const {
  return gpu_ ? gpu_->size() : impl_->size;
}
cv::Mat CodebookModel::background_image() const {
  return gpu_ ? gpu_->background() : impl_->background();
}
CodebookBackend CodebookModel::backend() const {
  return gpu_ ? CodebookBackend::Gpu : CodebookBackend::Cpu;
}
const std::string& CodebookModel::backend_info() const {
  return backend_info_;
}

}  // namespace throng::vision
