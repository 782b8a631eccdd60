// The codebook model on compute shaders (codebook_gpu.hpp). The GLSL below is the CPU model's
// per-pixel code (codebook.cpp) written again, function for function, for one invocation per
// pixel; the frame-level logic (CodebookGpu::Impl::apply) is the CPU's apply() with dispatches,
// its decisions made by the same detail::FrameSchedule (codebook_frame.hpp).
//
// Shader structure: one source, compiled once per kernel (K_TRAIN, K_FINISH, K_DETECT_FAST,
// K_DETECT_SLOW, K_AUX_END, K_GLOBAL), with the model's parameters baked in as constants (exact
// float bits). An invocation copies the words of its pixel's codebooks that it needs into private
// arrays (M[slot][field], H, A), works on them as the CPU does on its planes, and writes back what
// changed; a background pixel reads and writes only slot 0 of M (24 bytes). Counters are
// summed in shared memory per work group, then added to 8 global counters (atomics: the sums
// are the same in any order, so the model is deterministic run to run).
#include "codebook_gpu.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "codebook_frame.hpp"
#include "throng/gpu/compute.hpp"

namespace throng::vision {

namespace {

constexpr uint32_t kLocal = 64;    // invocations per work group
constexpr int kWordsPerSlot = 6;   // 11 uint16 fields, two to a uint32
constexpr int kFixedBindings = 7;  // frames (2), mask, protect, counters, gain, work list
enum Counter : int {
  kUnmatched,
  kPromoted,
  kDeleted,
  kMerged,
  kRefreshed,
  kWords,
  kListed,
  kCounters = 8
};

// Everything the kernels share. $-names are filled in by shader_source().
constexpr const char* kCommon = R"glsl(
layout(local_size_x = 64) in;

// Fields of a word, as in codebook.cpp (kB ... kRmax); field 11 is padding (always 0).
const int FB = 0, FG = 1, FR = 2, FIMIN = 3, FIMAX = 4, FF = 5, FQ = 6, FLAMBDA = 7, FP = 8,
          FRMIN = 9, FRMAX = 10, NF = 12;
const int C_UNMATCHED = 0, C_PROMOTED = 1, C_DELETED = 2, C_MERGED = 3, C_REFRESHED = 4,
          C_WORDS = 5, C_LISTED = 6;
const uint SWAP_AGE = 2u;         // kSwapAge
const uint SWEEP_PERIOD = 1024u;  // kSweepPeriod
const float INV256 = 1.0 / 256.0;

layout(std430, binding = BINDING_0) readonly buffer CurFrame { uint cur_frame[]; };
layout(std430, binding = BINDING_1) readonly buffer PrevFrame { uint prev_frame[]; };
layout(std430, binding = BINDING_2) buffer FgMask { uint fg_mask[]; };
layout(std430, binding = BINDING_3) readonly buffer Protect { uint protect_mask[]; };
layout(std430, binding = BINDING_4) buffer Counters { uint counters[8]; };
layout(std430, binding = BINDING_5) readonly buffer Gain { float gain[]; };
layout(std430, binding = BINDING_6) buffer WorkList { uint work_list[]; };  // detection pass 2

uniform uint now;          // frame index mod 2^16
uniform uint upd;          // detection: 1 updates the model, 0 only classifies
uniform uint sweep_phase;  // frame index mod SWEEP_PERIOD
uniform uint has_protect;
uniform uint new_lambda;   // training: a new word's negative run so far
uniform uint first;        // finish: the first training frame mod 2^16
uniform uint min_hits;     // aux end: words seen this often merge
uniform uint mode;         // global: 0 rescale by gain, 1 relearn from the frame
uniform uint items;        // invocations with work: pixels, or pass 2's listed pixels
uniform uint warm_up;      // 1: a dispatch that does nothing (llvmpipe compiles at first use)

uint M[MSA][NF];
#if HS > 0
uint H[HS][NF];
#endif
#if AS > 0
uint A[AS][NF];
#endif
shared uint group_counts[8];

void count_add(int c, uint v) { atomicAdd(group_counts[c], v); }

struct Px { float b, g, r, x2; uint qlo, qhi; };

uint cur_byte(uint j) { return (cur_frame[j >> 2u] >> ((j & 3u) * 8u)) & 0xffu; }
uint prev_byte(uint j) { return (prev_frame[j >> 2u] >> ((j & 3u) * 8u)) & 0xffu; }

Px make_px(float b, float g, float r) {
  Px x;
  x.b = b;
  x.g = g;
  x.r = r;
  x.x2 = b * b + g * g + r * r;
  x.qlo = uint(x.x2 * 0.25);
  x.qhi = uint(x.x2 * 0.25 + 0.75);
  return x;
}
Px pixel(uint i) {
  uint j = 3u * i;
  return make_px(float(cur_byte(j)), float(cur_byte(j + 1u)), float(cur_byte(j + 2u)));
}

uint age(uint now_, uint then_) { return (now_ - then_) & 0xffffu; }

// matches() of codebook.cpp: colour distortion (eps) and the brightness window.
bool match_word(uint ub, uint ug, uint ur, uint imin, uint imax, Px x, float eps_sq) {
  float vb = float(ub) * INV256, vg = float(ug) * INV256, vr = float(ur) * INV256;
  float v2 = vb * vb + vg * vg + vr * vr;
  float dot_ = x.b * vb + x.g * vg + x.r * vr;
  float imin4 = float(imin) * 4.0, imax4 = float(imax) * 4.0;
  float hi = max(min(B2 * imax4, imin4 * IA2), imax4 + D2);
  float lo = min(A2 * imax4, imin4 - D2);
  float v2s = v2 > 0.0 ? v2 : 1.0;
  float dots = v2 > 0.0 ? dot_ : 0.0;
  return x.x2 * v2s - dots * dots <= eps_sq * v2s && x.x2 >= lo && x.x2 <= hi;
}

uint blend(uint v, float x, float w) {
  float nv = float(v) + (x * 256.0 - float(v)) * w;
  return uint(clamp(nv + 0.5, 0.0, 65535.0));
}

$STORAGE
)glsl";

// One codebook's helpers: $B the private array, $S its slots, $O its first global slot.
constexpr const char* kBook = R"glsl(
void load_slot_$B(int k, uint i) {
  for (int w = 0; w < 6; ++w) {
    uint v = rd(uint($O + k), uint(w), i);
    $B[k][2 * w] = v & 0xffffu;
    $B[k][2 * w + 1] = v >> 16u;
  }
}
void store_slot_$B(int k, uint i) {
  for (int w = 0; w < 6; ++w)
    wr(uint($O + k), uint(w), i, $B[k][2 * w] | ($B[k][2 * w + 1] << 16u));
}
void load_$B(uint i) {
  for (int k = 0; k < $S; ++k) load_slot_$B(k, i);
}
void store_$B(uint i) {
  for (int k = 0; k < $S; ++k) store_slot_$B(k, i);
}
void erase_$B(uint i) {  // every slot empty, in storage
  for (int k = 0; k < $S; ++k)
    for (int w = 0; w < 6; ++w) wr(uint($O + k), uint(w), i, 0u);
}
int count_$B() {
  int k = 0;
  while (k < $S && $B[k][FF] != 0u) ++k;
  return k;
}
void clear_slot_$B(int k) {
  for (int f = 0; f < NF; ++f) $B[k][f] = 0u;
}
void remove_$B(int k) {
  for (int s = k; s + 1 < $S; ++s)
    for (int f = 0; f < NF; ++f) $B[s][f] = $B[s + 1][f];
  clear_slot_$B($S - 1);
}
void swap_$B(int a, int b) {
  for (int f = 0; f < NF; ++f) {
    uint t = $B[a][f];
    $B[a][f] = $B[b][f];
    $B[b][f] = t;
  }
}
uint gap_$B(int k, uint now_) {
  uint since = uint(max(0, int(age(now_, $B[k][FQ])) - 1));
  return max($B[k][FLAMBDA], since);
}
bool matches_$B(int k, Px x, float eps_sq) {
  return match_word($B[k][FB], $B[k][FG], $B[k][FR], $B[k][FIMIN], $B[k][FIMAX], x, eps_sq);
}
void update_$B(int k, Px x, uint now_) {
  uint f = $B[k][FF];
  float w = 1.0 / float(min(f + 1u, CAP));
  $B[k][FB] = blend($B[k][FB], x.b, w);
  $B[k][FG] = blend($B[k][FG], x.g, w);
  $B[k][FR] = blend($B[k][FR], x.r, w);
  $B[k][FIMIN] = min($B[k][FIMIN], x.qlo);
  $B[k][FIMAX] = max($B[k][FIMAX], x.qhi);
  $B[k][FF] = min(f + 1u, 65535u);
  $B[k][FLAMBDA] = gap_$B(k, now_);
  $B[k][FQ] = now_;
  $B[k][FRMIN] = min($B[k][FRMIN], x.qlo);
  $B[k][FRMAX] = max($B[k][FRMAX], x.qhi);
}
void set_word_$B(int k, Px x, uint now_, uint lambda) {
  $B[k][FB] = uint(x.b * 256.0);
  $B[k][FG] = uint(x.g * 256.0);
  $B[k][FR] = uint(x.r * 256.0);
  $B[k][FIMIN] = x.qlo;
  $B[k][FIMAX] = x.qhi;
  $B[k][FF] = 1u;
  $B[k][FQ] = now_;
  $B[k][FP] = now_;
  $B[k][FLAMBDA] = lambda;
  $B[k][FRMIN] = x.qlo;
  $B[k][FRMAX] = x.qhi;
  $B[k][11] = 0u;
}
int victim_$B(uint now_) {  // the first empty slot, else the one longest without a match
  int best = 0;
  uint best_age = 0u;
  for (int k = 0; k < $S; ++k) {
    if ($B[k][FF] == 0u) return k;
    uint a = age(now_, $B[k][FQ]);
    if (a >= best_age) {
      best_age = a;
      best = k;
    }
  }
  return best;
}
)glsl";

// Moving words of H or A into M ($B the source book).
constexpr const char* kIntoMain = R"glsl(
bool covered_$B(int ka) {  // an M word already matches the word's mean colour (eps1)
  Px x;
  x.b = float($B[ka][FB]) * INV256;
  x.g = float($B[ka][FG]) * INV256;
  x.r = float($B[ka][FR]) * INV256;
  x.x2 = x.b * x.b + x.g * x.g + x.r * x.r;
  for (int k = 0; k < MS && M[k][FF] != 0u; ++k)
    if (matches_M(k, x, EPS1)) return true;
  return false;
}
void insert_from_$B(int ks, uint now_) {
  int k = victim_M(now_);
  for (int f = 0; f < NF; ++f) M[k][f] = $B[ks][f];
  M[k][FLAMBDA] = 0u;
}
)glsl";

constexpr const char* kKernels = R"glsl(
#ifdef K_TRAIN
// Training (Kim 2005): match with eps1 and update, or a new word (in the slot with the longest
// gap when the book is full).
int victim_by_gap(uint now_) {
  int best = 0;
  uint worst = 0u;
  for (int k = 0; k < MS; ++k) {
    uint g = gap_M(k, now_);
    if (g >= worst) {
      worst = g;
      best = k;
    }
  }
  return best;
}
void run_pixel(uint i) {
  Px x = pixel(i);
  load_slot_M(0, i);  // most pixels match their first word: it alone is read and written
  if (M[0][FF] != 0u && matches_M(0, x, EPS1)) {
    update_M(0, x, now);
    store_slot_M(0, i);
    return;
  }
  load_M(i);
  int k = 0;
  for (; k < MS && M[k][FF] != 0u; ++k)
    if (matches_M(k, x, EPS1)) break;
  if (k < MS && M[k][FF] != 0u) {
    update_M(k, x, now);
  } else {
    int slot = k < MS ? k : victim_by_gap(now);
    set_word_M(slot, x, now, new_lambda);
  }
  store_M(i);
}
#endif

#ifdef K_FINISH
// End of training: wrap the negative run around, drop words whose run exceeds T_M, order the
// rest by frequency.
void run_pixel(uint i) {
  load_M(i);
  int top = -1;
  for (int k = 0; k < MS; ++k)
    if (M[k][FF] != 0u && (top < 0 || M[k][FF] > M[top][FF])) top = k;
  for (int k = MS - 1; k >= 0; --k) {
    if (M[k][FF] == 0u) continue;
    int q = int(age(M[k][FQ], first));
    int pp = int(age(M[k][FP], first));
    int wrapped = max(int(M[k][FLAMBDA]), TRAIN_N - q + pp - 1);
    if (wrapped > TRAIN_GAP || (k != top && M[k][FF] < TRAIN_MIN_HITS))
      remove_M(k);
    else
      M[k][FLAMBDA] = uint(wrapped);
  }
  int cnt = count_M();
  for (int k = 1; k < cnt; ++k)
    for (int j = k; j > 0 && M[j][FF] > M[j - 1][FF]; --j) swap_M(j, j - 1);
  count_add(C_WORDS, uint(cnt));
  store_M(i);
}
#endif

#if defined(K_DETECT_FAST) || defined(K_DETECT_SLOW)
bool still(uint xc, uint y) {  // no channel changed by MOTION or more over the 3x3 neighbourhood
  uint y0 = y > 0u ? y - 1u : 0u, y1 = min(HGT - 1u, y + 1u);
  uint x0 = xc > 0u ? xc - 1u : 0u, x1 = min(WID - 1u, xc + 1u);
  for (uint yy = y0; yy <= y1; ++yy)
    for (uint xx = x0; xx <= x1; ++xx) {
      uint j = 3u * (yy * WID + xx);
      for (uint c = 0u; c < 3u; ++c)
        if (abs(int(cur_byte(j + c)) - int(prev_byte(j + c))) >= MOTION) return false;
    }
  return true;
}
bool is_protected(uint i) {
  return has_protect != 0u && ((protect_mask[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu) != 0u;
}
// slot0_update_kernel of codebook.cpp: the matched slot-0 word, updated in storage (Lambda
// is left as it is, as there).
void slot0_update(uint i, Px x, uint w0, uint w1, uint w2) {
  uint w3 = rd(0u, 3u, i), w4 = rd(0u, 4u, i), w5 = rd(0u, 5u, i);
  uint f = w2 >> 16u;
  float wt = 1.0 / float(min(f + 1u, CAP));
  float ub = float(w0 & 0xffffu), ug = float(w0 >> 16u), ur = float(w1 & 0xffffu);
  uint nb = uint(int(ub + (x.b * 256.0 - ub) * wt + 0.5));
  uint ng = uint(int(ug + (x.g * 256.0 - ug) * wt + 0.5));
  uint nr = uint(int(ur + (x.r * 256.0 - ur) * wt + 0.5));
  uint imin = min(w1 >> 16u, x.qlo), imax = max(w2 & 0xffffu, x.qhi);
  uint nf = min(f + 1u, 65535u);
  uint rmin = min(w4 >> 16u, x.qlo), rmax = max(w5 & 0xffffu, x.qhi);
  wr(0u, 0u, i, nb | (ng << 16u));
  wr(0u, 1u, i, nr | (imin << 16u));
  wr(0u, 2u, i, imax | (nf << 16u));
  wr(0u, 3u, i, now | (w3 & 0xffff0000u));
  wr(0u, 4u, i, (w4 & 0xffffu) | (rmin << 16u));
  wr(0u, 5u, i, rmax | (w5 & 0xffff0000u));
}
#if HS > 0
void cache_pixel(Px x) {  // Kim's cache: drop after T_H, update or add, promote after T_add
  for (int k = HS - 1; k >= 0; --k)
    if (H[k][FF] != 0u && gap_H(k, now) > CACHE_DROP) remove_H(k);
  int k = 0;
  for (; k < HS && H[k][FF] != 0u; ++k)
    if (matches_H(k, x, EPS2)) break;
  if (k < HS && H[k][FF] != 0u) {
    update_H(k, x, now);
    if (H[k][FF] >= CACHE_ADD) {
      insert_from_H(k, now);
      remove_H(k);
      count_add(C_PROMOTED, 1u);
    }
  } else {
    set_word_H(victim_H(now), x, now, 0u);
  }
}
#endif
#if AS > 0
void aux_pixel(Px x) {  // the seed's auxiliary codebook learns a still pixel (eps1)
  int k = 0;
  for (; k < AS && A[k][FF] != 0u; ++k)
    if (matches_A(k, x, EPS1)) break;
  if (k < AS && A[k][FF] != 0u)
    update_A(k, x, now);
  else
    set_word_A(victim_A(now), x, now, 0u);
}
#endif
// Detection in two passes, so that the few pixels slot 0 does not match (and the sweep's row)
// run the long code alone: on a GPU a warp of background pixels skips it, and llvmpipe, which
// executes every branch of a SIMD group, runs it for the listed pixels only. Pass 1 (every
// pixel) tests and updates slot 0 and lists the rest; pass 2 (the list, in any order: each
// entry is its own pixel) is the CPU's slow_row and sweep_row.
#ifdef K_DETECT_FAST
void run_pixel(uint i) {
  Px x = pixel(i);
  uint w0 = rd(0u, 0u, i), w1 = rd(0u, 1u, i), w2 = rd(0u, 2u, i);
  bool m0 = (w2 >> 16u) != 0u &&
            match_word(w0 & 0xffffu, w0 >> 16u, w1 & 0xffffu, w1 >> 16u, w2 & 0xffffu, x, EPS2);
  if (m0 && upd != 0u) slot0_update(i, x, w0, w1, w2);
  bool sweep = upd != 0u && (i / WID) % SWEEP_PERIOD == sweep_phase;
  if (!m0 || sweep) work_list[atomicAdd(counters[C_LISTED], 1u)] = i | (m0 ? 0x80000000u : 0u);
}
#endif
#ifdef K_DETECT_SLOW
void run_pixel(uint entry) {
  uint e = work_list[entry];
  uint i = e & 0x7fffffffu;
  bool m0 = (e >> 31u) != 0u;
  Px x = pixel(i);
  uint y = i / WID, xc = i - y * WID;
  bool have_m = false, dirty_m = false;
#if HS > 0
  bool have_h = false, dirty_h = false;
#endif
#if AS > 0
  bool dirty_a = false;
#endif
  if (!m0) {
    load_M(i);
    have_m = true;
    bool hit = false;
    for (int k = 1; k < MS && M[k][FF] != 0u; ++k) {
      if (!matches_M(k, x, EPS2)) continue;
      hit = true;
      if (upd != 0u) {
        update_M(k, x, now);
        if (age(now, M[k - 1][FQ]) >= SWAP_AGE) swap_M(k, k - 1);
        dirty_m = true;
      }
      break;
    }
    if (!hit) {
      count_add(C_UNMATCHED, 1u);
      atomicOr(fg_mask[i >> 2u], 0xffu << ((i & 3u) * 8u));
      if (upd != 0u && !is_protected(i) && (HS > 0 || AS > 0) && still(xc, y)) {
#if HS > 0
        load_H(i);
        have_h = true;
        cache_pixel(x);
        dirty_h = true;
        dirty_m = true;
#endif
#if AS > 0
        load_A(i);
        aux_pixel(x);
        dirty_a = true;
#endif
      }
    }
  }
  // The stale-word sweep, one row in SWEEP_PERIOD per frame (sweep_row of codebook.cpp).
  if (upd != 0u && y % SWEEP_PERIOD == sweep_phase) {
    if (!have_m) load_M(i);  // with pass 1's update of slot 0
    for (int k = MS - 1; k >= 0; --k)
      if (M[k][FF] != 0u && age(now, M[k][FQ]) > DELETE_FRAMES) {
        remove_M(k);
        count_add(C_DELETED, 1u);
        dirty_m = true;
      }
#if HS > 0
    if (!have_h) load_H(i);
    for (int k = HS - 1; k >= 0; --k)
      if (H[k][FF] != 0u && gap_H(k, now) > CACHE_DROP) {
        remove_H(k);
        dirty_h = true;
      }
#endif
  }
  if (dirty_m) store_M(i);
#if HS > 0
  if (dirty_h) store_H(i);
#endif
#if AS > 0
  if (dirty_a) store_A(i);
#endif
}
#endif
#endif

#ifdef K_AUX_END
// End of an aux cycle: drop spurious words, merge consistent ones into M, give M words seen in
// the cycle its brightness range.
void run_pixel(uint i) {
  load_M(i);
  load_A(i);
  for (int k = AS - 1; k >= 0; --k) {
    if (A[k][FF] == 0u) continue;
    if (gap_A(k, now) > AUX_MAX_GAP) {
      remove_A(k);
    } else if (A[k][FF] >= min_hits) {
      if (!covered_A(k)) {
        insert_from_A(k, now);
        count_add(C_MERGED, 1u);
      }
      remove_A(k);
    }
  }
  int cnt = count_M();
  for (int k = 0; k < cnt; ++k) {
    if (M[k][FRMAX] != 0u) {
      M[k][FIMIN] = M[k][FRMIN];
      M[k][FIMAX] = M[k][FRMAX];
      count_add(C_REFRESHED, 1u);
    }
    M[k][FRMIN] = 65535u;
    M[k][FRMAX] = 0u;
  }
  count_add(C_WORDS, uint(cnt));
  store_M(i);
  store_A(i);
}
#endif

#ifdef K_GLOBAL
// A global illumination change: rescale every M word by the gain the CPU fitted (mode 0,
// compensate_gain) or relearn from the frame (mode 1); either way H and A start empty.
void run_pixel(uint i) {
  if (mode == 0u) {
    load_M(i);
    float g[3] = float[3](gain[3u * i], gain[3u * i + 1u], gain[3u * i + 2u]);
    for (int k = 0; k < MS && M[k][FF] != 0u; ++k) {
      float before = 0.0, after = 0.0;
      for (int ch = 0; ch < 3; ++ch) {
        float v = float(M[k][FB + ch]);
        float nv = clamp(v * g[ch], 0.0, 65280.0);
        before += v * v;
        after += nv * nv;
        M[k][FB + ch] = uint(nv + 0.5);
      }
      float r = before > 0.0 ? after / before : (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) / 3.0;
      M[k][FIMIN] = uint(clamp(float(M[k][FIMIN]) * r, 0.0, 65535.0) + 0.5);
      M[k][FIMAX] = uint(clamp(float(M[k][FIMAX]) * r, 0.0, 65535.0) + 0.5);
      M[k][FRMIN] = 65535u;
      M[k][FRMAX] = 0u;
    }
  } else {
    for (int k = 0; k < MS; ++k) clear_slot_M(k);
    set_word_M(0, pixel(i), now, 0u);
  }
  store_M(i);
#if HS > 0
  erase_H(i);
#endif
#if AS > 0
  erase_A(i);
#endif
}
#endif

void main() {
  if (gl_LocalInvocationIndex < 8u) group_counts[gl_LocalInvocationIndex] = 0u;
  memoryBarrierShared();
  barrier();
  uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;
  if (i < items && warm_up == 0u) run_pixel(i);
  memoryBarrierShared();
  barrier();
  if (gl_LocalInvocationIndex < 8u && group_counts[gl_LocalInvocationIndex] != 0u)
    atomicAdd(counters[gl_LocalInvocationIndex], group_counts[gl_LocalInvocationIndex]);
}
)glsl";

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
}

std::string book(const char* text, const char* name, int slots, int offset) {
  std::string s = text;
  replace_all(s, "$B", name);
  replace_all(s, "$S", std::to_string(slots));
  replace_all(s, "$O", std::to_string(offset));
  return s;
}

// A float constant with its exact bits (the CPU's MatchConsts, computed the same way).
std::string exact(float v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "uintBitsToFloat(0x%08xu)", std::bit_cast<uint32_t>(v));
  return buf;
}

struct Layout {
  int ms = 0, hs = 0, as = 0;  // slots of M, H, A
  int per_block = 1;           // slots per storage buffer
  int blocks = 1;
  [[nodiscard]] int total() const { return ms + hs + as; }
};

std::string shader_source(const char* kernel, const Layout& l, const CodebookParams& p,
                          cv::Size size) {
  std::string out = fmt::format("#define {}\n", kernel);
  const auto def = [&](const char* name, const std::string& v) {
    out += fmt::format("#define {} {}\n", name, v);
  };
  const auto u = [](int64_t v) { return fmt::format("{}u", v); };
  def("NPIX", u(static_cast<int64_t>(size.area())));
  def("WID", u(size.width));
  def("HGT", u(size.height));
  def("MS", std::to_string(l.ms));
  def("MSA", std::to_string(std::max(l.ms, 1)));
  def("HS", std::to_string(l.hs));
  def("AS", std::to_string(l.as));
  def("PER", u(l.per_block));
  for (int k = 0; k < kFixedBindings; ++k)  // GLSL 4.30 takes literal binding numbers only
    out += fmt::format("#define BINDING_{} {}\n", k, l.blocks + k);
  const float a2 = p.alpha * p.alpha, b2 = p.beta * p.beta;
  def("A2", exact(a2));
  def("B2", exact(b2));
  def("IA2", exact(1.0f / a2));
  def("D2", exact(p.dark_margin * p.dark_margin));
  def("EPS1", exact(p.eps1 * p.eps1));
  def("EPS2", exact(p.eps2 * p.eps2));
  def("CAP", u(p.mean_max_weight));
  def("CACHE_ADD", u(p.cache_add_frames));
  def("CACHE_DROP", u(p.cache_drop_frames));
  def("DELETE_FRAMES", u(p.delete_frames));
  def("AUX_MAX_GAP", u(p.aux_max_gap));
  def("MOTION", std::to_string(p.motion_threshold));
  def("TRAIN_N", std::to_string(p.training_frames));
  def("TRAIN_GAP", std::to_string(p.training_max_gap));
  def("TRAIN_MIN_HITS", u(detail::training_min_hits(p)));

  // Storage: the slot planes over `blocks` buffers; rd/wr address (global slot, word, pixel).
  std::string storage;
  std::string rd =
      "uint rd(uint s, uint w, uint i) {\n  uint idx = ((s % PER) * 6u + w) * NPIX + i;\n"
      "  switch (s / PER) {\n";
  std::string wr =
      "void wr(uint s, uint w, uint i, uint v) {\n  uint idx = ((s % PER) * 6u + w) * "
      "NPIX + i;\n  switch (s / PER) {\n";
  for (int b = 0; b < l.blocks; ++b) {
    storage +=
        fmt::format("layout(std430, binding = {0}) buffer Slots{0} {{ uint w[]; }} s{0};\n", b);
    rd += fmt::format("    case {0}u: return s{0}.w[idx];\n", b);
    wr += fmt::format("    case {0}u: s{0}.w[idx] = v; break;\n", b);
  }
  rd += "  }\n  return 0u;\n}\n";
  wr += "  }\n}\n";
  storage += rd;
  storage += wr;
  storage += book(kBook, "M", l.ms, 0);
  if (l.hs > 0) {
    storage += book(kBook, "H", l.hs, l.ms);
    storage += book(kIntoMain, "H", l.hs, l.ms);
  }
  if (l.as > 0) {
    storage += book(kBook, "A", l.as, l.ms + l.hs);
    storage += book(kIntoMain, "A", l.as, l.ms + l.hs);
  }
  std::string common = kCommon;
  replace_all(common, "$STORAGE", storage);
  out += common;
  out += kKernels;
  return out;
}

uint32_t u32(int64_t v) {
  return static_cast<uint32_t>(v);
}

}  // namespace

struct CodebookGpu::Impl {
  cv::Size size;
  CodebookParams p;
  size_t n = 0;
  Layout layout;
  CodebookStats st;
  detail::FrameSchedule schedule;  // the frame-level decisions, as on the CPU
  int cur = 0;                     // which frame buffer holds the current frame
  bool have_prev = false;
  std::unique_ptr<gpu::ComputeContext> ctx;

  // GL objects: made and destroyed with the context current.
  struct Gl {
    std::vector<gpu::Buffer> slots;
    std::array<gpu::Buffer, 2> frames;
    gpu::Buffer mask, protect, counters, gain, work_list;
    gpu::Program train, finish, detect_fast, detect_slow, global;
    std::optional<gpu::Program> aux_end;  // with an auxiliary codebook only
    // The context is lost: its objects went with it; drop the names (gpu::Buffer::forget).
    void forget() noexcept {
      for (gpu::Buffer& b : slots) b.forget();
      for (gpu::Buffer* b : {&frames[0], &frames[1], &mask, &protect, &counters, &gain, &work_list})
        b->forget();
      for (gpu::Program* q : {&train, &finish, &detect_fast, &detect_slow, &global}) q->forget();
      if (aux_end) aux_end->forget();
    }
    Gl(const Layout& l, const CodebookParams& p, cv::Size s)
        : train("codebook_train", shader_source("K_TRAIN", l, p, s)),
          finish("codebook_finish_training", shader_source("K_FINISH", l, p, s)),
          detect_fast("codebook_detect", shader_source("K_DETECT_FAST", l, p, s)),
          detect_slow("codebook_detect_listed", shader_source("K_DETECT_SLOW", l, p, s)),
          global("codebook_global_change", shader_source("K_GLOBAL", l, p, s)) {
      if (l.as > 0) aux_end.emplace("codebook_aux_end", shader_source("K_AUX_END", l, p, s));
    }
  };
  std::unique_ptr<Gl> gl;

  size_t block_limit = 0;  // largest storage buffer, bytes (0: the device's)

  Impl(cv::Size s, const CodebookParams& params, size_t max_block_bytes)
      : size(s), p(params), block_limit(max_block_bytes) {
    n = static_cast<size_t>(s.width) * static_cast<size_t>(s.height);
    if (p.training_max_gap <= 0) p.training_max_gap = std::max(1, p.training_frames / 2);
    ctx = gpu::ComputeContext::create();
    gpu::ComputeContext::Scope scope(*ctx);
    try {
      allocate();
    } catch (...) {
      gl.reset();  // with the context current
      throw;
    }
  }

  void allocate() {
    const cv::Size s = size;
    layout.ms = p.max_codewords;
    layout.hs = p.cache_codewords;
    layout.as = p.aux_codewords;
    auto max_block = static_cast<size_t>(std::max<int64_t>(ctx->info().max_ssbo_bytes, 0));
    if (block_limit > 0) max_block = std::min(max_block, block_limit);
    const size_t slot_bytes = kWordsPerSlot * sizeof(uint32_t) * n;
    constexpr double mib = 1 << 20;
    if (slot_bytes > max_block || 12 * n > max_block)
      throw gpu::GpuError(fmt::format(
          "codebook: a {}x{} image needs {:.1f} MiB storage blocks; the device's largest is "
          "{:.1f} MiB",
          s.width, s.height, static_cast<double>(std::max(slot_bytes, 12 * n)) / mib,
          static_cast<double>(max_block) / mib));
    layout.per_block = static_cast<int>(
        std::min<size_t>(static_cast<size_t>(layout.total()), max_block / slot_bytes));
    layout.blocks = (layout.total() + layout.per_block - 1) / layout.per_block;
    GLint max_blocks = 0;
    glGetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &max_blocks);
    if (layout.blocks + kFixedBindings > max_blocks)
      throw gpu::GpuError(
          "codebook: the model needs " + std::to_string(layout.blocks + kFixedBindings) +
          " storage blocks per shader; the device allows " + std::to_string(max_blocks));
    gl = std::make_unique<Gl>(layout, p, s);
    for (int b = 0; b < layout.blocks; ++b) {
      const int in_block = std::min(layout.per_block, layout.total() - b * layout.per_block);
      gpu::Buffer buf;
      buf.clear(static_cast<size_t>(in_block) * slot_bytes);  // every slot empty
      gl->slots.push_back(std::move(buf));
    }
    // Byte planes read as whole uint words by the kernels: rounded up to a word, so the last
    // pixel of an odd-sized frame does not read past the buffer.
    const auto words = [](size_t bytes) { return (bytes + 3) / 4 * 4; };
    for (auto& f : gl->frames) f.reserve(words(3 * n));
    gl->mask.reserve(words(n));
    gl->protect.reserve(words(n));
    gl->counters.clear(kCounters * sizeof(uint32_t));
    gl->gain.reserve(12 * n);
    gl->work_list.reserve(4 * n);
    gpu::check("codebook: allocating the model");
    // llvmpipe compiles a program at its first dispatch (seconds for detection): here, not
    // in the middle of a stream.
    bind();
    for (const gpu::Program* prog :
         {&gl->train, &gl->finish, &gl->detect_fast, &gl->detect_slow, &gl->global}) {
      prog->set("warm_up", 1u);
      run(*prog, 1);
      prog->set("warm_up", 0u);
    }
    if (gl->aux_end) {
      gl->aux_end->set("warm_up", 1u);
      run(*gl->aux_end, 1);
      gl->aux_end->set("warm_up", 0u);
    }
    glFinish();
    gpu::check("codebook: compiling the kernels");
  }

  ~Impl() {
    if (!gl) return;
    try {
      gpu::ComputeContext::Scope scope(*ctx);
      gl.reset();
    } catch (const gpu::GpuError&) {
      gl->forget();  // a context that cannot be made current: its objects go with it
      gl.reset();
    }
  }

  void bind() const {
    for (size_t b = 0; b < gl->slots.size(); ++b) gl->slots[b].bind(static_cast<GLuint>(b));
    const auto base = static_cast<GLuint>(layout.blocks);
    gl->frames[static_cast<size_t>(cur)].bind(base);
    gl->frames[static_cast<size_t>(1 - cur)].bind(base + 1);
    gl->mask.bind(base + 2);
    gl->protect.bind(base + 3);
    gl->counters.bind(base + 4);
    gl->gain.bind(base + 5);
    gl->work_list.bind(base + 6);
  }

  // A dispatch over `items` (every pixel by default), then a barrier for what follows.
  void run(const gpu::Program& program, size_t items = 0) const {
    if (items == 0) items = n;
    program.set("items", u32(static_cast<int64_t>(items)));
    program.dispatch_1d(items, kLocal);
    gpu::storage_barrier();
  }

  std::array<uint32_t, kCounters> read_counters() const {
    std::array<uint32_t, kCounters> c{};
    gl->counters.download(std::span<uint32_t>(c));
    return c;
  }

  // Detection over the whole frame; the foreground count (and, when updating, the cache's
  // promotions and the sweep's deletions) from the counters.
  std::array<uint32_t, kCounters> detect(bool update, bool has_protect) {
    gl->mask.clear(n);
    gl->counters.clear(kCounters * sizeof(uint32_t));
    for (const gpu::Program* d : {&gl->detect_fast, &gl->detect_slow}) {
      d->set("now", u32(st.frames & 0xffff));
      d->set("upd", update ? 1u : 0u);
      d->set("sweep_phase", u32(st.frames % 1024));
      d->set("has_protect", has_protect ? 1u : 0u);
    }
    run(gl->detect_fast);
    uint32_t listed = 0;  // pass 1's list of pixels for pass 2
    gl->counters.download(&listed, sizeof listed, kListed * sizeof(uint32_t));
    if (listed > 0) run(gl->detect_slow, listed);
    return read_counters();
  }

  cv::Mat background() const {
    gpu::ComputeContext::Scope scope(*ctx);
    std::vector<uint32_t> planes(2 * n);
    gl->slots[0].download(planes.data(), planes.size() * sizeof(uint32_t));  // words 0, 1
    cv::Mat img(size, CV_8UC3);
    auto* out = img.ptr<uint8_t>();
    for (size_t i = 0; i < n; ++i) {
      const uint32_t w0 = planes[i], w1 = planes[n + i];
      const uint32_t v[3] = {w0 & 0xffffu, w0 >> 16, w1 & 0xffffu};
      for (size_t ch = 0; ch < 3; ++ch) out[3 * i + ch] = static_cast<uint8_t>((v[ch] + 128) >> 8);
    }
    return img;
  }

  void apply(const cv::Mat& bgr, cv::Mat& mask, const cv::Mat& protect) {
    gpu::ComputeContext::Scope scope(*ctx);
    mask.create(size, CV_8UC1);
    const cv::Mat frame = bgr.isContinuous() ? bgr : bgr.clone();
    gl->frames[static_cast<size_t>(cur)].upload(frame.data, 3 * n);
    if (!have_prev) {  // the first frame is its own previous frame (the CPU's prev = clone)
      gl->frames[static_cast<size_t>(1 - cur)].upload(frame.data, 3 * n);
      have_prev = true;
    }
    bind();
    const auto now = u32(st.frames & 0xffff);
    if (st.training) {
      gl->train.set("now", now);
      gl->train.set("new_lambda", u32(std::min<int64_t>(st.frames, 0xffff)));
      run(gl->train);
      mask.setTo(0);
      st.foreground_pixels = 0;
      st.foreground_fraction = 0;
      if (st.frames + 1 >= p.training_frames) {
        gl->counters.clear(kCounters * sizeof(uint32_t));
        gl->finish.set("first", u32((st.frames + 1 - p.training_frames) & 0xffff));
        run(gl->finish);
        st.training = false;
        st.mean_codewords = read_counters()[kWords] / static_cast<double>(n);
        schedule.training_done(st);
      }
      gpu::check("codebook: training");
      finish_frame();
      return;
    }

    const bool has_protect = !protect.empty();
    if (has_protect) {
      const cv::Mat prot = protect.isContinuous() ? protect : protect.clone();
      gl->protect.upload(prot.data, n);
    }
    auto c = detect(true, has_protect);
    int64_t unmatched = c[kUnmatched];
    st.cache_promoted += c[kPromoted];
    st.deleted += c[kDeleted];

    // Global illumination change (seed 003): decided here, as on the CPU.
    const auto total = static_cast<int64_t>(n);
    if (const auto change = schedule.global_change(p, unmatched, total, st);
        change != detail::FrameSchedule::Change::None) {
      if (change == detail::FrameSchedule::Change::Relearn) {
        gl->global.set("mode", 1u);
      } else {
        // The gain surface is fitted on the CPU (codebook_frame.hpp) to the slot-0 means read
        // back, then applied to every word on the GPU.
        const cv::Mat gain = detail::gain_field(frame, background(), p.gain_cell);
        gl->gain.upload(gain.ptr<float>(), 12 * n);
        gl->global.set("mode", 0u);
      }
      gl->global.set("now", now);
      run(gl->global);                                     // also empties H and A
      unmatched = detect(false, has_protect)[kUnmatched];  // this frame's mask, re-adapted
    }

    if (const int hits = schedule.aux_cycle_hits(p, st); hits > 0) {
      gl->counters.clear(kCounters * sizeof(uint32_t));
      gl->aux_end->set("now", now);
      gl->aux_end->set("min_hits", u32(hits));
      run(*gl->aux_end);
      c = read_counters();
      st.aux_merged += c[kMerged];
      st.aux_refreshed += c[kRefreshed];
      st.mean_codewords = c[kWords] / static_cast<double>(n);
    }
    schedule.end_frame(unmatched, total, st);
    // The mask: one byte per pixel, packed little-endian four to a word on the GPU.
    if (mask.isContinuous()) {
      gl->mask.download(mask.data, n);
    } else {
      cv::Mat packed(size, CV_8UC1);
      gl->mask.download(packed.data, n);
      packed.copyTo(mask);
    }
    gpu::check("codebook: detection");
    finish_frame();
  }

  void finish_frame() {
    cur = 1 - cur;  // this frame is the next one's previous frame
    ++st.frames;
  }
};

CodebookGpu::CodebookGpu(cv::Size size, CodebookParams params, size_t max_block_bytes)
    : impl_(std::make_unique<Impl>(size, params, max_block_bytes)) {}
CodebookGpu::~CodebookGpu() = default;

void CodebookGpu::apply(const cv::Mat& bgr, cv::Mat& mask, const cv::Mat& protect) {
  impl_->apply(bgr, mask, protect);
}
const CodebookStats& CodebookGpu::stats() const {
  return impl_->st;
}
const CodebookParams& CodebookGpu::params() const {
  return impl_->p;
}
cv::Size CodebookGpu::size() const {
  return impl_->size;
}
cv::Mat CodebookGpu::background() const {
  return impl_->background();
}
std::string CodebookGpu::device() const {
  return impl_->ctx->info().describe();
}

}  // namespace throng::vision
