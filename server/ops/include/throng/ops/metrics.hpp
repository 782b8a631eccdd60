#pragma once
// A small metric registry rendered in the Prometheus text exposition format, version 0.0.4
// (https://prometheus.io/docs/instrumenting/exposition_formats/).
//
// Threading: series are registered (rarely: at start-up, or when a camera first appears) under
// the registry's mutex, which allocates. Each registration returns a pointer to the series
// that stays valid for the registry's lifetime; updating through it is one relaxed atomic
// operation, never allocates and never locks, so the simulation thread can update every tick.
// render() runs on the HTTP thread: it takes the mutex only to walk the families, and reads
// each value atomically. A scrape that races with updates sees every value as it was at some
// moment during the scrape (values are not one consistent cut across series); a histogram's
// buckets are always cumulative and its `+Inf` bucket always equals its `_count`.
//
// Families: every series of a name shares its type, help text and label names (in order);
// series of a family are told apart by their label values. Families and series are rendered
// in registration order.

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "throng/sim/status.hpp"

namespace throng::ops {

// Label name/value pairs of one series, e.g. {{"camera", "north"}, {"stage", "blobs"}}.
using Labels = std::vector<std::pair<std::string, std::string>>;

// A metric name: [a-zA-Z_:][a-zA-Z0-9_:]*.
[[nodiscard]] bool valid_metric_name(std::string_view name);
// A label name: [a-zA-Z_][a-zA-Z0-9_]*, not starting with "__" (reserved by Prometheus).
[[nodiscard]] bool valid_label_name(std::string_view name);

// The format's escapes: a label value escapes backslash, double quote and newline; help text
// escapes backslash and newline.
[[nodiscard]] std::string escape_label_value(std::string_view value);
[[nodiscard]] std::string escape_help(std::string_view help);
// A sample value as the format writes it: shortest round-trip decimal, "+Inf", "-Inf", "NaN".
[[nodiscard]] std::string format_value(double value);

// A value that only goes up (or is reset with its process).
class Counter {
public:
  void inc(double by = 1.0) { value_.fetch_add(by, std::memory_order_relaxed); }
  // For mirroring a total that another component keeps (bytes sent by the network thread):
  // the caller guarantees it never decreases.
  void set_total(double total) { value_.store(total, std::memory_order_relaxed); }
  [[nodiscard]] double value() const { return value_.load(std::memory_order_relaxed); }

private:
  std::atomic<double> value_{0.0};
};

// A value that goes up and down.
class Gauge {
public:
  void set(double value) { value_.store(value, std::memory_order_relaxed); }
  void inc(double by = 1.0) { value_.fetch_add(by, std::memory_order_relaxed); }
  [[nodiscard]] double value() const { return value_.load(std::memory_order_relaxed); }

private:
  std::atomic<double> value_{0.0};
};

// Observations counted into fixed buckets (upper bounds, strictly increasing, finite; `+Inf`
// is implicit). observe() is a short search over the bounds and three relaxed atomics.
class Histogram {
public:
  explicit Histogram(std::vector<double> bounds);
  void observe(double value);

  struct Snapshot {
    std::vector<double> bounds;
    std::vector<uint64_t> cumulative;  // bounds.size() + 1 entries, the last is +Inf
    double sum = 0;
    uint64_t count = 0;  // == cumulative.back()
  };
  [[nodiscard]] Snapshot snapshot() const;
  [[nodiscard]] const std::vector<double>& bounds() const { return bounds_; }

private:
  std::vector<double> bounds_;
  std::unique_ptr<std::atomic<uint64_t>[]> counts_;  // per bucket, not cumulative; last: +Inf
  std::atomic<double> sum_{0.0};
};

enum class MetricType { Counter, Gauge, Histogram };

class Registry {
public:
  Registry() = default;
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  // Adds one series. The first series of a name creates its family; later ones must agree
  // on type, help and label names (and, for histograms, bounds). Errors (InvalidArgument):
  // an invalid metric or label name, a repeated label name, a series already registered,
  // a disagreement with the family, "le" as a histogram label, bad histogram bounds.
  sim::Result<Counter*> add_counter(std::string_view name, std::string_view help,
                                    const Labels& labels = {});
  sim::Result<Gauge*> add_gauge(std::string_view name, std::string_view help,
                                const Labels& labels = {});
  sim::Result<Histogram*> add_histogram(std::string_view name, std::string_view help,
                                        const std::vector<double>& bounds,
                                        const Labels& labels = {});

  // Every family: `# HELP`, `# TYPE`, then its samples, one per line, each line ending "\n".
  [[nodiscard]] std::string render() const;

private:
  struct Series {
    Labels labels;
    std::string label_text;  // rendered `k="v",...` without braces, built at registration
    std::unique_ptr<Counter> counter;
    std::unique_ptr<Gauge> gauge;
    std::unique_ptr<Histogram> histogram;
  };
  struct Family {
    std::string name;
    std::string help;
    MetricType type;
    std::vector<std::string> label_names;
    std::vector<double> bounds;  // histograms
    std::deque<Series> series;
  };
  sim::Result<Series*> add_series(std::string_view name, std::string_view help, MetricType type,
                                  const Labels& labels, const std::vector<double>* bounds);

  mutable std::mutex mutex_;
  std::deque<Family> families_;  // deque: stable addresses as families are added
};

}  // namespace throng::ops
