#include "throng/ops/metrics.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

namespace throng::ops {

namespace {

using sim::ErrorCode;
using sim::Status;

bool name_char(char c, bool first, bool colon) {
  const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
  if (alpha || (colon && c == ':')) return true;
  return !first && c >= '0' && c <= '9';
}

Status invalid(std::string message) {
  return Status::error(ErrorCode::InvalidArgument, std::move(message));
}

const char* type_name(MetricType type) {
  switch (type) {
    case MetricType::Counter:
      return "counter";
    case MetricType::Gauge:
      return "gauge";
    case MetricType::Histogram:
      return "histogram";
  }
  return "untyped";
}

void append_sample(std::string& out, std::string_view name, std::string_view suffix,
                   std::string_view labels, std::string_view extra_label, double value) {
  out += name;
  out += suffix;
  if (!labels.empty() || !extra_label.empty()) {
    out += '{';
    out += labels;
    if (!labels.empty() && !extra_label.empty()) out += ',';
    out += extra_label;
    out += '}';
  }
  out += ' ';
  out += format_value(value);
  out += '\n';
}

}  // namespace

bool valid_metric_name(std::string_view name) {
  if (name.empty()) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    if (!name_char(name[i], i == 0, true)) return false;
  }
  return true;
}

bool valid_label_name(std::string_view name) {
  if (name.empty() || name.starts_with("__")) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    if (!name_char(name[i], i == 0, false)) return false;
  }
  return true;
}

std::string escape_label_value(std::string_view value) {
  std::string out;
  out.reserve(value.size());
  for (const char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string escape_help(std::string_view help) {
  std::string out;
  out.reserve(help.size());
  for (const char c : help) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string format_value(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  // Shortest round-trip digits; plain decimals where they stay short (counts, byte totals,
  // bucket bounds such as 0.0005, which scrapers and people expect written so), exponents
  // for the very small and very large.
  const double magnitude = std::fabs(value);
  const bool fixed = value == 0.0 || (magnitude >= 1e-4 && magnitude < 1e15);
  char buffer[64];
  const auto [end, ec] =
      fixed ? std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed)
            : std::to_chars(buffer, buffer + sizeof buffer, value);
  if (ec != std::errc{}) return "NaN";  // cannot happen with 64 bytes; never emit garbage
  return {buffer, end};
}

// ---- Histogram ------------------------------------------------------------------------------

Histogram::Histogram(std::vector<double> bounds)
    : bounds_(std::move(bounds)),
      counts_(std::make_unique<std::atomic<uint64_t>[]>(bounds_.size() + 1)) {}

void Histogram::observe(double value) {
  if (std::isnan(value)) return;  // it belongs in no bucket and would poison the sum
  // The first bound >= value: Prometheus buckets are "less than or equal".
  const size_t bucket = static_cast<size_t>(
      std::lower_bound(bounds_.begin(), bounds_.end(), value) - bounds_.begin());
  counts_[bucket].fetch_add(1, std::memory_order_relaxed);
  sum_.fetch_add(value, std::memory_order_relaxed);
}

Histogram::Snapshot Histogram::snapshot() const {
  Snapshot s;
  s.bounds = bounds_;
  s.cumulative.resize(bounds_.size() + 1);
  uint64_t running = 0;
  for (size_t i = 0; i <= bounds_.size(); ++i) {
    running += counts_[i].load(std::memory_order_relaxed);
    s.cumulative[i] = running;
  }
  // The count is the +Inf bucket by construction, so the two always agree even mid-update.
  s.count = running;
  s.sum = sum_.load(std::memory_order_relaxed);
  return s;
}

// ---- Registry -------------------------------------------------------------------------------

sim::Result<Registry::Series*> Registry::add_series(std::string_view name, std::string_view help,
                                                    MetricType type, const Labels& labels,
                                                    const std::vector<double>* bounds) {
  if (!valid_metric_name(name)) {
    return invalid("invalid metric name '" + std::string(name) + "'");
  }
  std::vector<std::string> label_names;
  for (const auto& [label, value] : labels) {
    if (!valid_label_name(label)) {
      return invalid("metric " + std::string(name) + ": invalid label name '" + label + "'");
    }
    if (type == MetricType::Histogram && label == "le") {
      return invalid("metric " + std::string(name) + ": 'le' is reserved for histogram buckets");
    }
    if (std::find(label_names.begin(), label_names.end(), label) != label_names.end()) {
      return invalid("metric " + std::string(name) + ": label '" + label + "' given twice");
    }
    label_names.push_back(label);
  }
  if (bounds) {
    if (bounds->empty()) return invalid("histogram " + std::string(name) + ": no buckets");
    for (size_t i = 0; i < bounds->size(); ++i) {
      if (!std::isfinite((*bounds)[i]) || (i > 0 && !((*bounds)[i] > (*bounds)[i - 1]))) {
        return invalid("histogram " + std::string(name) +
                       ": bucket bounds must be finite and strictly increasing");
      }
    }
  }

  std::string label_text;
  for (const auto& [label, value] : labels) {
    if (!label_text.empty()) label_text += ',';
    label_text += label;
    label_text += "=\"";
    label_text += escape_label_value(value);
    label_text += '"';
  }

  const std::lock_guard lock(mutex_);
  auto family = std::find_if(families_.begin(), families_.end(),
                             [&](const Family& f) { return f.name == name; });
  if (family == families_.end()) {
    families_.push_back(Family{std::string(name),
                               std::string(help),
                               type,
                               label_names,
                               bounds ? *bounds : std::vector<double>{},
                               {}});
    family = std::prev(families_.end());
  } else {
    if (family->type != type || family->help != help) {
      return invalid("metric " + std::string(name) +
                     " already registered with another type or help text");
    }
    if (family->label_names != label_names) {
      return invalid("metric " + std::string(name) + " already registered with other label names");
    }
    if (bounds && family->bounds != *bounds) {
      return invalid("histogram " + std::string(name) +
                     " already registered with other bucket bounds");
    }
    for (const Series& s : family->series) {
      if (s.labels == labels) {
        return invalid("metric " + std::string(name) + "{" + label_text + "} already registered");
      }
    }
  }
  Series& series = family->series.emplace_back();
  series.labels = labels;
  series.label_text = std::move(label_text);
  switch (type) {
    case MetricType::Counter:
      series.counter = std::make_unique<Counter>();
      break;
    case MetricType::Gauge:
      series.gauge = std::make_unique<Gauge>();
      break;
    case MetricType::Histogram:
      series.histogram = std::make_unique<Histogram>(*bounds);
      break;
  }
  return &series;
}

sim::Result<Counter*> Registry::add_counter(std::string_view name, std::string_view help,
                                            const Labels& labels) {
  auto series = add_series(name, help, MetricType::Counter, labels, nullptr);
  if (!series) return series.error();
  return (*series)->counter.get();
}

sim::Result<Gauge*> Registry::add_gauge(std::string_view name, std::string_view help,
                                        const Labels& labels) {
  auto series = add_series(name, help, MetricType::Gauge, labels, nullptr);
  if (!series) return series.error();
  return (*series)->gauge.get();
}

sim::Result<Histogram*> Registry::add_histogram(std::string_view name, std::string_view help,
                                                const std::vector<double>& bounds,
                                                const Labels& labels) {
  auto series = add_series(name, help, MetricType::Histogram, labels, &bounds);
  if (!series) return series.error();
  return (*series)->histogram.get();
}

std::string Registry::render() const {
  std::string out;
  const std::lock_guard lock(mutex_);
  for (const Family& family : families_) {
    out += "# HELP ";
    out += family.name;
    out += ' ';
    out += escape_help(family.help);
    out += "\n# TYPE ";
    out += family.name;
    out += ' ';
    out += type_name(family.type);
    out += '\n';
    for (const Series& series : family.series) {
      if (series.counter) {
        append_sample(out, family.name, "", series.label_text, "", series.counter->value());
      } else if (series.gauge) {
        append_sample(out, family.name, "", series.label_text, "", series.gauge->value());
      } else if (series.histogram) {
        const Histogram::Snapshot s = series.histogram->snapshot();
        for (size_t i = 0; i < s.cumulative.size(); ++i) {
          const std::string le =
              "le=\"" + (i < s.bounds.size() ? format_value(s.bounds[i]) : "+Inf") + "\"";
          append_sample(out, family.name, "_bucket", series.label_text, le,
                        static_cast<double>(s.cumulative[i]));
        }
        append_sample(out, family.name, "_sum", series.label_text, "", s.sum);
        append_sample(out, family.name, "_count", series.label_text, "",
                      static_cast<double>(s.count));
      }
    }
  }
  return out;
}

}  // namespace throng::ops
