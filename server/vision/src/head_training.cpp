#include "throng/vision/head_training.hpp"

#include "throng/vision/synthetic.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ml.hpp>

namespace throng::vision {

namespace {

// Independent seeds for each segment's sets: one draw of the generator never shifts another.
uint64_t mix(uint64_t seed, uint64_t a, uint64_t b) {
  uint64_t z = seed ^ (a * 0x9e3779b97f4a7c15ULL) ^ (b * 0xc2b2ae3d27d4eb4fULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

enum SetKind : uint64_t { kTrain = 1, kPool = 2, kValidation = 3, kHeldOut = 4 };

// One id per (kind, round): mining rounds never reuse the validation or held-out sets.
uint64_t set_id(uint64_t kind, int round) {
  return (kind << 32) | static_cast<uint32_t>(round);
}

cv::Mat descriptors(const std::vector<cv::Mat>& patches, const HeadWindowParams& window,
                    bool mirrored) {
  cv::Mat out(static_cast<int>(patches.size() * (mirrored ? 2 : 1)), kSlbpDims, CV_32F);
  cv::Mat flipped;
  int row = 0;
  for (const cv::Mat& p : patches) {
    patch_descriptor(p, window, out.ptr<float>(row++));
    if (mirrored) {
      cv::flip(p, flipped, 1);
      patch_descriptor(flipped, window, out.ptr<float>(row++));
    }
  }
  return out;
}

struct Linear {
  std::vector<float> w;
  float b = 0;
  [[nodiscard]] float decision(const float* x) const {
    double acc = b;
    for (size_t k = 0; k < w.size(); ++k) acc += w[k] * x[k];
    return static_cast<float>(acc);
  }
};

// A C-SVC with `kernel` trained on positives (label +1) and negatives (-1).
cv::Ptr<cv::ml::SVM> train_svm(const cv::Mat& pos, const cv::Mat& neg, int kernel, double c) {
  cv::Mat samples;
  cv::vconcat(pos, neg, samples);
  cv::Mat labels(samples.rows, 1, CV_32S, cv::Scalar(-1));
  labels.rowRange(0, pos.rows).setTo(1);
  auto svm = cv::ml::SVM::create();
  svm->setType(cv::ml::SVM::C_SVC);
  svm->setKernel(kernel);
  svm->setC(c);
  svm->setTermCriteria(
      cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, 100000, 1e-4));
  svm->train(cv::ml::TrainData::create(samples, cv::ml::ROW_SAMPLE, labels));
  return svm;
}

// OpenCV orders the classes by label, so which side of a decision is "positive" depends on
// its internals: `negate` the stage when the positives score lower on average.
template <class Stage, class Negate>
void orient(const Stage& stage, const cv::Mat& pos, const cv::Mat& neg, Negate&& negate) {
  double mp = 0, mn = 0;
  for (int r = 0; r < pos.rows; ++r) mp += stage.decision(pos.ptr<float>(r));
  for (int r = 0; r < neg.rows; ++r) mn += stage.decision(neg.ptr<float>(r));
  if (mp / std::max(1, pos.rows) < mn / std::max(1, neg.rows)) negate();
}

// A linear C-SVC as w . x + b.
Linear train_linear(const cv::Mat& pos, const cv::Mat& neg, double c) {
  const auto svm = train_svm(pos, neg, cv::ml::SVM::LINEAR, c);
  // A linear SVM's support vectors come compressed into one (OpenCV 4.x): decision
  // = alpha * (sv . x) - rho.
  const cv::Mat sv = svm->getSupportVectors();
  cv::Mat alpha, idx;
  const double rho = svm->getDecisionFunction(0, alpha, idx);
  const double a = alpha.at<double>(0);
  Linear l;
  l.w.resize(kSlbpDims);
  for (int k = 0; k < kSlbpDims; ++k)
    l.w[static_cast<size_t>(k)] = static_cast<float>(a * sv.at<float>(0, k));
  l.b = static_cast<float>(-rho);
  orient(l, pos, neg, [&] {
    for (float& v : l.w) v = -v;
    l.b = -l.b;
  });
  return l;
}

PatchScore score_rows(const HeadSegment& s, const cv::Mat& pos, const cv::Mat& neg) {
  PatchScore score;
  for (int r = 0; r < pos.rows; ++r)
    (HeadModel::margin(s, pos.ptr<float>(r)) >= 0 ? score.tp : score.fn) += 1;
  for (int r = 0; r < neg.rows; ++r)
    (HeadModel::margin(s, neg.ptr<float>(r)) >= 0 ? score.fp : score.tn) += 1;
  return score;
}

// A histogram-intersection-kernel C-SVC as per-dimension tables (HikStage).
HikStage train_hik(const cv::Mat& pos, const cv::Mat& neg, double c, int* support_vectors) {
  const auto svm = train_svm(pos, neg, cv::ml::SVM::INTER, c);
  const cv::Mat sv = svm->getSupportVectors();
  cv::Mat alpha, idx;
  const double rho = svm->getDecisionFunction(0, alpha, idx);
  *support_vectors = sv.rows;
  HikStage h;
  h.bias = static_cast<float>(-rho);
  h.table.assign(static_cast<size_t>(kSlbpDims) * kHikKnots, 0.0f);
  std::vector<double> acc(static_cast<size_t>(kHikKnots));
  for (int k = 0; k < kSlbpDims; ++k) {
    std::fill(acc.begin(), acc.end(), 0.0);
    for (int i = 0; i < alpha.cols * alpha.rows; ++i) {
      const double a = alpha.at<double>(i);
      const float v = sv.at<float>(idx.at<int>(i), k);
      for (int j = 0; j < kHikKnots; ++j)
        acc[static_cast<size_t>(j)] += a * std::min<double>(v, double(j) / (kHikKnots - 1));
    }
    for (int j = 0; j < kHikKnots; ++j)
      h.table[static_cast<size_t>(k) * kHikKnots + static_cast<size_t>(j)] =
          static_cast<float>(acc[static_cast<size_t>(j)]);
  }
  orient(h, pos, neg, [&] {
    for (float& v : h.table) v = -v;
    h.bias = -h.bias;
  });
  return h;
}

// Rows of m whose linear decision under s is >= gate, at most `limit` (the highest first
// when `hardest`, else evenly spread).
cv::Mat rows_passing(const HeadSegment& s, const cv::Mat& m, float gate, int limit, bool hardest) {
  std::vector<std::pair<float, int>> pass;
  for (int r = 0; r < m.rows; ++r) {
    const float d = HeadModel::decision(s, m.ptr<float>(r));
    if (d >= gate) pass.emplace_back(d, r);
  }
  if (hardest) {
    std::sort(pass.begin(), pass.end(), [](auto& a, auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    if (pass.size() > static_cast<size_t>(limit)) pass.resize(static_cast<size_t>(limit));
  } else if (pass.size() > static_cast<size_t>(limit)) {
    std::vector<std::pair<float, int>> spread;
    for (int i = 0; i < limit; ++i)
      spread.push_back(pass[static_cast<size_t>(i) * pass.size() / static_cast<size_t>(limit)]);
    pass = std::move(spread);
  }
  cv::Mat out(static_cast<int>(pass.size()), kSlbpDims, CV_32F);
  for (size_t i = 0; i < pass.size(); ++i)
    m.row(pass[i].second).copyTo(out.row(static_cast<int>(i)));
  return out;
}

// The threshold with the best F1 over decision values of positives and negatives, where
// `missed` more positives are already lost (stopped by an earlier stage).
float best_f1_threshold(std::vector<std::pair<float, bool>> d, int positives, int missed) {
  std::sort(d.begin(), d.end(), [](auto& a, auto& b) { return a.first > b.first; });
  int tp = 0, fp = 0;
  double best_f1 = -1;
  float best = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    (d[i].second ? tp : fp) += 1;
    if (i + 1 < d.size() && d[i + 1].first == d[i].first) continue;
    const double f1 = 2.0 * tp / (2.0 * tp + fp + (positives - tp) + missed);
    if (f1 > best_f1) {
      best_f1 = f1;
      // Halfway to the next lower value, so that small numeric differences between the
      // trainer and the detector's fast path do not flip a sample.
      best = i + 1 < d.size() ? 0.5f * (d[i].first + d[i + 1].first) : d[i].first - 1e-3f;
    }
  }
  return best;
}

// The threshold with the best F1 on (pos, neg); ties: the higher (fewer false positives).
float best_threshold(const HeadSegment& s, const cv::Mat& pos, const cv::Mat& neg) {
  std::vector<std::pair<float, bool>> d;
  for (int r = 0; r < pos.rows; ++r)
    d.emplace_back(HeadModel::decision(s, pos.ptr<float>(r)), true);
  for (int r = 0; r < neg.rows; ++r)
    d.emplace_back(HeadModel::decision(s, neg.ptr<float>(r)), false);
  return best_f1_threshold(std::move(d), pos.rows, 0);
}

// The segment as the model file gives it back (its precision), so that what is scored is what
// is shipped.
Status through_file(HeadSegment& segment, const HeadWindowParams& window) {
  HeadModel tmp;
  tmp.window = window;
  tmp.segments.push_back(segment);
  auto back = HeadModel::parse(tmp.to_json(), "(in memory)");
  if (!back) return back.error();
  segment = back->segments[0];
  return Ok{};
}

Status validate(const HeadTrainConfig& c) {
  auto bad = [](const std::string& why) { return Error{ErrorCode::BadInput, "train: " + why}; };
  if (c.segment_edges_deg.size() < 2) return bad("at least two segment edges");
  for (size_t i = 0; i < c.segment_edges_deg.size(); ++i) {
    const float e = c.segment_edges_deg[i];
    if (!(e >= 0 && e <= 90) || (i > 0 && !(e > c.segment_edges_deg[i - 1])))
      return bad("segment edges must ascend within [0, 90]");
  }
  if (c.positives < 1 || c.initial_negatives < 1 || c.pool_negatives < 0 || c.rounds < 0 ||
      c.max_hard_per_round < 0 || c.validation_positives < 1 || c.validation_negatives < 1 ||
      c.held_out_positives < 1 || c.held_out_negatives < 1)
    return bad("sample counts must be positive (rounds, pool may be 0)");
  if (!(c.c > 0) || !(c.hik_c > 0)) return bad("C must be positive");
  if (c.footage_clips < 0 || c.footage_frames < 1 || c.footage_step < 1 ||
      c.footage_negatives_per_frame < 0)
    return bad("footage: clips >= 0, frames and step >= 1, negatives >= 0");
  if (!(c.gate_recall > 0 && c.gate_recall <= 1)) return bad("gate_recall must be in (0, 1]");
  if (c.hik_max_positives < 1 || c.hik_max_negatives < 1) return bad("HIK sample caps >= 1");
  if (!(c.window.smooth_sigma_px >= 0 && c.window.smooth_sigma_px <= kMaxSmoothSigmaPx))
    return bad(fmt::format("smoothing sigma must be in [0, {}]", kMaxSmoothSigmaPx));
  return Ok{};
}

PatchSet make_set(const HeadTrainConfig& c, size_t segment, uint64_t kind, int round, int pos,
                  int neg) {
  PatchSetConfig p;
  p.seed = mix(c.seed, segment + 1, set_id(kind, round));
  p.positives = pos;
  p.negatives = neg;
  p.min_tilt_deg = c.segment_edges_deg[segment];
  p.max_tilt_deg = c.segment_edges_deg[segment + 1];
  p.window = c.window;
  PatchSet set = generate_patches(p);
  if (c.footage_clips > 0) {
    // Footage does not depend on the segment (one clip spans every tilt): seed by set only.
    PatchSet f = footage_patches(c, mix(c.seed, 0x5eed, set_id(kind, round)), p.min_tilt_deg,
                                 p.max_tilt_deg);
    if (pos > 1) set.positives.insert(set.positives.end(), f.positives.begin(), f.positives.end());
    set.negatives.insert(set.negatives.end(), f.negatives.begin(), f.negatives.end());
    set.negative_kinds.insert(set.negative_kinds.end(), f.negative_kinds.begin(),
                              f.negative_kinds.end());
  }
  return set;
}

}  // namespace

PatchSet footage_patches(const HeadTrainConfig& config, uint64_t seed, float min_tilt_deg,
                         float max_tilt_deg) {
  PatchSet out;
  const HeadWindowParams& win = config.window;
  constexpr float kCentre = kPatchSide / 2.0f;
  // A negative's centre is at least this far from every head (canonical px), as the
  // generator's part-of-person negatives.
  const float away = 0.45f * kSlbpWindow;
  cv::Mat gray, patch, near_people;
  for (int clip = 0; clip < config.footage_clips; ++clip) {
    cv::RNG rng(mix(seed, static_cast<uint64_t>(clip), 77));
    SyntheticConfig sc;
    sc.seed = mix(seed, static_cast<uint64_t>(clip), 1);
    sc.people = 8 + rng.uniform(0, 14);
    sc.camera_height_m = rng.uniform(3.5, 6.5);
    sc.fov_deg = rng.uniform(70.0, 105.0);
    sc.groups = rng.uniform(0.2, 0.7);
    sc.noise = rng.uniform(1.0, 6.0);
    sc.shadow = rng.uniform(0.0, 0.5);
    sc.light_azimuth_deg = rng.uniform(0.0, 360.0);
    sc.light_elevation_deg = rng.uniform(35.0, 80.0);
    if (rng.uniform(0.0, 1.0) < 0.25) sc.lights = {{0.0, false}};
    sc.frames = static_cast<int64_t>(config.footage_frames) * config.footage_step;
    SyntheticSource source(sc);
    const Calibration& calib = source.calibration();
    for (int64_t f = 0; f < sc.frames; ++f) {
      auto frame = source.next();
      if (!frame) break;
      if (f % config.footage_step != 0) continue;
      cv::cvtColor(frame->image, gray, cv::COLOR_BGR2GRAY);
      std::vector<cv::Point2f> heads;
      for (const GroundTruthPerson& p : source.ground_truth()) {
        if (!p.visible) continue;
        heads.push_back(calib.floor_to_image(p.floor, p.height_m - 0.1f));
      }
      for (size_t i = 0; i < heads.size(); ++i) {
        const GroundTruthPerson* p = nullptr;
        size_t seen = 0;
        for (const GroundTruthPerson& g : source.ground_truth())
          if (g.visible && seen++ == i) p = &g;
        if (p == nullptr || p->visibility < 0.95f) continue;
        const double tilt = view_tilt_deg(calib, p->floor, win);
        if (tilt < min_tilt_deg || tilt >= max_tilt_deg) continue;
        const cv::Point2f at(kCentre + rng.uniform(-1.5f, 1.5f),
                             kCentre + rng.uniform(-1.5f, 1.5f));
        const cv::Matx23d a = canonical_transform(calib, p->floor, heads[i], at, win);
        cv::warpAffine(gray, patch, a, {kPatchSide, kPatchSide}, cv::INTER_LINEAR,
                       cv::BORDER_REPLICATE);
        out.positives.push_back(patch.clone());
        out.positive_tilt_deg.push_back(static_cast<float>(tilt));
      }
      // Negatives: points on and around people (the detector's regions, grown).
      cv::dilate(source.true_mask(), near_people,
                 cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
      std::vector<cv::Point> points;
      cv::findNonZero(near_people, points);
      if (points.empty()) continue;
      for (int k = 0; k < config.footage_negatives_per_frame; ++k) {
        const cv::Point q =
            points[static_cast<size_t>(rng.uniform(0, static_cast<int>(points.size())))];
        const cv::Point2f qf(static_cast<float>(q.x), static_cast<float>(q.y));
        const cv::Point2f floor = calib.image_to_floor(qf, 0.75f * win.head_height_m);
        const double tilt = view_tilt_deg(calib, floor, win);
        if (tilt < min_tilt_deg || tilt >= max_tilt_deg) continue;
        const cv::Matx23d a = canonical_transform(calib, floor, qf, {kCentre, kCentre}, win);
        bool far = true;
        for (const cv::Point2f& h : heads) {
          const double cx = a(0, 0) * h.x + a(0, 1) * h.y + a(0, 2) - kCentre;
          const double cy = a(1, 0) * h.x + a(1, 1) * h.y + a(1, 2) - kCentre;
          if (cx * cx + cy * cy < away * away) far = false;
        }
        if (!far) continue;
        cv::warpAffine(gray, patch, a, {kPatchSide, kPatchSide}, cv::INTER_LINEAR,
                       cv::BORDER_REPLICATE);
        out.negatives.push_back(patch.clone());
        out.negative_kinds.push_back(NegativeKind::PartOfPerson);
        out.negative_tilt_deg.push_back(static_cast<float>(tilt));
      }
    }
  }
  return out;
}

void patch_descriptor(const cv::Mat& patch, const HeadWindowParams& window, float* out) {
  CV_Assert(patch.type() == CV_8UC1 && patch.rows == kPatchSide && patch.cols == kPatchSide);
  cv::Mat prepared = patch.clone(), codes;
  prepare_canonical(prepared, window);
  lbp_codes(prepared, codes);
  const SlbpIntegral integral(codes);
  slbp_descriptor(integral, {kPatchMargin, kPatchMargin}, out);
}

PatchScore score_patches(const HeadSegment& segment, const HeadWindowParams& window,
                         const std::vector<cv::Mat>& positives,
                         const std::vector<cv::Mat>& negatives) {
  return score_rows(segment, descriptors(positives, window, false),
                    descriptors(negatives, window, false));
}

Result<HeadModel> train_head_model(const HeadTrainConfig& config, HeadTrainReport* report) {
  if (Status ok = validate(config); !ok) return ok.error();
  HeadModel model;
  model.window = config.window;
  HeadTrainReport local;
  HeadTrainReport& rep = report ? *report : local;
  rep = {};
  for (size_t s = 0; s + 1 < config.segment_edges_deg.size(); ++s) {
    const auto start = std::chrono::steady_clock::now();
    SegmentTrainReport sr;
    sr.min_tilt_deg = config.segment_edges_deg[s];
    sr.max_tilt_deg = config.segment_edges_deg[s + 1];
    const PatchSet train =
        make_set(config, s, kTrain, 0, config.positives, config.initial_negatives);
    const cv::Mat pos = descriptors(train.positives, config.window, true);
    cv::Mat neg = descriptors(train.negatives, config.window, false);
    sr.positives = pos.rows;
    sr.negatives_per_round.push_back(neg.rows);
    std::vector<Linear> stages{train_linear(pos, neg, config.c)};
    for (int round = 1; round <= config.rounds && config.pool_negatives > 0; ++round) {
      const PatchSet pool = make_set(config, s, kPool, round, 1, config.pool_negatives);
      const cv::Mat cand = descriptors(pool.negatives, config.window, false);
      // N_n: what every earlier classifier takes for a head, hardest first.
      std::vector<std::pair<float, int>> hard;
      for (int r = 0; r < cand.rows; ++r) {
        float least = 1e30f;
        bool all = true;
        for (const Linear& l : stages) {
          const float d = l.decision(cand.ptr<float>(r));
          least = std::min(least, d);
          if (d < 0) {
            all = false;
            break;
          }
        }
        if (all) hard.emplace_back(least, r);
      }
      std::sort(hard.begin(), hard.end(), [](auto& a, auto& b) {
        return a.first != b.first ? a.first > b.first : a.second < b.second;
      });
      if (hard.size() > static_cast<size_t>(config.max_hard_per_round))
        hard.resize(static_cast<size_t>(config.max_hard_per_round));
      sr.negatives_per_round.push_back(static_cast<int>(hard.size()));
      if (hard.empty()) break;
      cv::Mat rows(static_cast<int>(hard.size()), kSlbpDims, CV_32F);
      for (size_t i = 0; i < hard.size(); ++i)
        cand.row(hard[i].second).copyTo(rows.row(static_cast<int>(i)));
      cv::Mat merged;
      cv::vconcat(neg, rows, merged);
      neg = merged;
      // L_n on P and N_n (the cascade's next stage), then the final one on P and every N.
      stages.push_back(train_linear(pos, rows, config.c));
    }
    const Linear final_stage = stages.size() > 1 ? train_linear(pos, neg, config.c) : stages[0];

    HeadSegment seg;
    seg.max_tilt_deg = s + 2 == config.segment_edges_deg.size() ? 90.0f : sr.max_tilt_deg;
    seg.bias = final_stage.b;
    seg.weights = final_stage.w;
    // Round-trip through the file's precision before tuning, so the shipped model is the one
    // that was scored.
    if (Status ok = through_file(seg, config.window); !ok) return ok.error();
    const PatchSet val = make_set(config, s, kValidation, 0, config.validation_positives,
                                  config.validation_negatives);
    const cv::Mat vpos = descriptors(val.positives, config.window, false),
                  vneg = descriptors(val.negatives, config.window, false);
    seg.threshold = best_threshold(seg, vpos, vneg);
    sr.validation_linear = score_rows(seg, vpos, vneg);
    if (config.hik) {
      // The gate: the linear threshold that keeps gate_recall of the validation positives.
      std::vector<float> pd;
      for (int r = 0; r < vpos.rows; ++r)
        pd.push_back(HeadModel::decision(seg, vpos.ptr<float>(r)));
      std::sort(pd.begin(), pd.end());
      const size_t cut =
          static_cast<size_t>((1.0 - config.gate_recall) * static_cast<double>(pd.size()));
      const float gate = pd.empty()
                             ? seg.threshold
                             : std::min(seg.threshold, pd[std::min(cut, pd.size() - 1)] - 1e-3f);
      const PatchSet fresh = make_set(config, s, kPool, 99, 1, config.pool_negatives);
      cv::Mat all_neg;
      cv::vconcat(neg, descriptors(fresh.negatives, config.window, false), all_neg);
      const cv::Mat hp = rows_passing(seg, pos, gate, config.hik_max_positives, false);
      const cv::Mat hn = rows_passing(seg, all_neg, gate, config.hik_max_negatives, true);
      if (hp.rows > 0 && hn.rows > 0) {
        HeadSegment cascade = seg;
        cascade.threshold = gate;
        cascade.hik = train_hik(hp, hn, config.hik_c, &sr.hik_support_vectors);
        // Its threshold: the best F1 on the validation windows through the gate.
        std::vector<std::pair<float, bool>> d;
        int missed = 0;
        for (int r = 0; r < vpos.rows; ++r) {
          if (HeadModel::decision(cascade, vpos.ptr<float>(r)) < gate)
            ++missed;
          else
            d.emplace_back(cascade.hik->decision(vpos.ptr<float>(r)), true);
        }
        for (int r = 0; r < vneg.rows; ++r)
          if (HeadModel::decision(cascade, vneg.ptr<float>(r)) >= gate)
            d.emplace_back(cascade.hik->decision(vneg.ptr<float>(r)), false);
        cascade.hik->threshold = best_f1_threshold(d, vpos.rows - missed, missed);
        if (Status ok = through_file(cascade, config.window); !ok) return ok.error();
        if (score_rows(cascade, vpos, vneg).f1() > sr.validation_linear.f1()) {
          seg = std::move(cascade);
          sr.hik = true;
        }
      }
    }
    if (Status ok = through_file(seg, config.window); !ok) return ok.error();
    sr.threshold = seg.threshold;
    sr.validation = score_rows(seg, vpos, vneg);

    const PatchSet held =
        make_set(config, s, kHeldOut, 0, config.held_out_positives, config.held_out_negatives);
    const cv::Mat hpos = descriptors(held.positives, config.window, false),
                  hneg = descriptors(held.negatives, config.window, false);
    sr.held_out = score_rows(seg, hpos, hneg);
    for (size_t r = 0; r < held.negatives.size(); ++r) {
      const std::string kind = negative_kind_name(held.negative_kinds[r]);
      auto it = std::find_if(sr.held_out_by_kind.begin(), sr.held_out_by_kind.end(),
                             [&](auto& e) { return e.first == kind; });
      if (it == sr.held_out_by_kind.end()) {
        sr.held_out_by_kind.emplace_back(kind, PatchScore{});
        it = std::prev(sr.held_out_by_kind.end());
      }
      (HeadModel::margin(seg, hneg.ptr<float>(static_cast<int>(r))) >= 0 ? it->second.fp
                                                                         : it->second.tn) += 1;
    }
    rep.held_out.tp += sr.held_out.tp;
    rep.held_out.fp += sr.held_out.fp;
    rep.held_out.fn += sr.held_out.fn;
    rep.held_out.tn += sr.held_out.tn;
    sr.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    spdlog::info(
        "segment [{}, {}) deg: {} positives, negatives per round {}, threshold {:.3f}, "
        "validation F1 linear {:.4f} / model {:.4f} (HIK stage: {}, {} support vectors), "
        "held-out precision {:.4f} recall {:.4f} ({:.1f} s)",
        sr.min_tilt_deg, sr.max_tilt_deg, sr.positives, fmt::join(sr.negatives_per_round, "/"),
        sr.threshold, sr.validation_linear.f1(), sr.validation.f1(), sr.hik ? "kept" : "not kept",
        sr.hik_support_vectors, sr.held_out.precision(), sr.held_out.recall(), sr.seconds);
    model.segments.push_back(std::move(seg));
    rep.segments.push_back(std::move(sr));
  }
  return model;
}

}  // namespace throng::vision
