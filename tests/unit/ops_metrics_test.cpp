// The metric registry and its Prometheus text (exposition format 0.0.4): exact output for
// counters, gauges and histograms, escapes, name validation, refusals, and updates racing a
// scrape.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "throng/ops/metrics.hpp"

namespace {

using throng::ops::Labels;
using throng::ops::Registry;

TEST(OpsMetrics, MetricNamesFollowTheFormat) {
  for (const char* good : {"a", "_", ":", "throng_up", "ns:sub_total", "A9_:", "x1"}) {
    EXPECT_TRUE(throng::ops::valid_metric_name(good)) << good;
  }
  for (const char* bad : {"", "9a", "a-b", "a b", "a.b", "é", "a{", "a\"", "a\n"}) {
    EXPECT_FALSE(throng::ops::valid_metric_name(bad)) << bad;
  }
}

TEST(OpsMetrics, LabelNamesFollowTheFormat) {
  for (const char* good : {"kind", "_x", "camera_2", "A"}) {
    EXPECT_TRUE(throng::ops::valid_label_name(good)) << good;
  }
  for (const char* bad : {"", "__reserved", "9", "a:b", "a-b", "a b"}) {
    EXPECT_FALSE(throng::ops::valid_label_name(bad)) << bad;
  }
}

TEST(OpsMetrics, InvalidNamesAreRefusedWithAReason) {
  Registry r;
  auto bad_name = r.add_counter("1st_total", "help");
  ASSERT_FALSE(bad_name.ok());
  EXPECT_NE(bad_name.error().message.find("1st_total"), std::string::npos);
  EXPECT_FALSE(r.add_gauge("a-b", "help").ok());
  EXPECT_FALSE(r.add_gauge("g", "help", {{"bad-label", "v"}}).ok());
  EXPECT_FALSE(r.add_gauge("g", "help", {{"__name__", "v"}}).ok());
  EXPECT_FALSE(r.add_gauge("g", "help", {{"a", "1"}, {"a", "2"}}).ok());
  EXPECT_FALSE(r.add_histogram("h", "help", {1.0}, {{"le", "1"}}).ok());
  EXPECT_EQ(r.render(), "");  // nothing refused left a trace
}

TEST(OpsMetrics, FamiliesMustAgreeAndSeriesAreUnique) {
  Registry r;
  ASSERT_TRUE(r.add_gauge("g", "help", {{"kind", "a"}}).ok());
  EXPECT_TRUE(r.add_gauge("g", "help", {{"kind", "b"}}).ok());
  EXPECT_FALSE(r.add_gauge("g", "help", {{"kind", "a"}}).ok());        // same series
  EXPECT_FALSE(r.add_counter("g", "help", {{"kind", "c"}}).ok());      // other type
  EXPECT_FALSE(r.add_gauge("g", "other help", {{"kind", "c"}}).ok());  // other help
  EXPECT_FALSE(r.add_gauge("g", "help", {{"role", "c"}}).ok());        // other label names
  EXPECT_FALSE(r.add_gauge("g", "help").ok());                         // no labels
  ASSERT_TRUE(r.add_histogram("h", "help", {1.0, 2.0}, {{"k", "a"}}).ok());
  EXPECT_FALSE(r.add_histogram("h", "help", {1.0, 3.0}, {{"k", "b"}}).ok());  // other bounds
}

TEST(OpsMetrics, HistogramBoundsMustIncreaseAndBeFinite) {
  Registry r;
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(r.add_histogram("h", "help", {}).ok());
  EXPECT_FALSE(r.add_histogram("h", "help", {1.0, 1.0}).ok());
  EXPECT_FALSE(r.add_histogram("h", "help", {2.0, 1.0}).ok());
  EXPECT_FALSE(r.add_histogram("h", "help", {1.0, inf}).ok());
  EXPECT_FALSE(r.add_histogram("h", "help", {std::nan("")}).ok());
  EXPECT_TRUE(r.add_histogram("h", "help", {-1.0, 0.0, 1.0}).ok());
}

TEST(OpsMetrics, ValuesAreWrittenAsTheFormatExpects) {
  using throng::ops::format_value;
  EXPECT_EQ(format_value(0), "0");
  EXPECT_EQ(format_value(42), "42");
  EXPECT_EQ(format_value(-3.5), "-3.5");
  EXPECT_EQ(format_value(0.0005), "0.0005");
  EXPECT_EQ(format_value(0.1), "0.1");  // shortest round trip, not 0.1000000000000000055
  EXPECT_EQ(format_value(0.0167), "0.0167");
  EXPECT_EQ(format_value(250000), "250000");
  EXPECT_EQ(format_value(123456789012345.0), "123456789012345");
  EXPECT_EQ(format_value(1e-5), "1e-05");
  EXPECT_EQ(format_value(2e20), "2e+20");
  EXPECT_EQ(std::stod(format_value(0.1 + 0.2)), 0.1 + 0.2);  // round trips
  EXPECT_EQ(format_value(std::numeric_limits<double>::infinity()), "+Inf");
  EXPECT_EQ(format_value(-std::numeric_limits<double>::infinity()), "-Inf");
  EXPECT_EQ(format_value(std::nan("")), "NaN");
}

TEST(OpsMetrics, EscapesLabelValuesAndHelp) {
  EXPECT_EQ(throng::ops::escape_label_value("a\\b\"c\nd"), "a\\\\b\\\"c\\nd");
  EXPECT_EQ(throng::ops::escape_help("x\\y\"z\nw"), "x\\\\y\"z\\nw");  // quotes stay in help
}

TEST(OpsMetrics, RendersCountersAndGaugesExactly) {
  Registry r;
  auto* requests = *r.add_counter("requests_total", "Requests\nserved \\ so far");
  auto* north = *r.add_gauge("tracks", "Tracks", {{"camera", "north \"gate\""}});
  auto* south = *r.add_gauge("tracks", "Tracks", {{"camera", "c:\\cam\n2"}});
  auto* two = *r.add_gauge("two_labels", "Two", {{"b", "1"}, {"a", "2"}});
  requests->inc();
  requests->inc(2.5);
  north->set(3);
  south->set(-1.25);
  two->inc(7);
  EXPECT_EQ(r.render(),
            "# HELP requests_total Requests\\nserved \\\\ so far\n"
            "# TYPE requests_total counter\n"
            "requests_total 3.5\n"
            "# HELP tracks Tracks\n"
            "# TYPE tracks gauge\n"
            "tracks{camera=\"north \\\"gate\\\"\"} 3\n"
            "tracks{camera=\"c:\\\\cam\\n2\"} -1.25\n"
            "# HELP two_labels Two\n"
            "# TYPE two_labels gauge\n"
            "two_labels{b=\"1\",a=\"2\"} 7\n");
}

TEST(OpsMetrics, RendersHistogramsWithCumulativeBuckets) {
  Registry r;
  auto* h = *r.add_histogram("tick_seconds", "Tick time", {0.1, 0.5, 1}, {{"shard", "a"}});
  for (double v : {0.05, 0.1, 0.7, 3.0}) h->observe(v);  // 0.1 is in le="0.1": bounds are <=
  h->observe(std::nan(""));                              // ignored
  EXPECT_EQ(r.render(),
            "# HELP tick_seconds Tick time\n"
            "# TYPE tick_seconds histogram\n"
            "tick_seconds_bucket{shard=\"a\",le=\"0.1\"} 2\n"
            "tick_seconds_bucket{shard=\"a\",le=\"0.5\"} 2\n"
            "tick_seconds_bucket{shard=\"a\",le=\"1\"} 3\n"
            "tick_seconds_bucket{shard=\"a\",le=\"+Inf\"} 4\n"
            "tick_seconds_sum{shard=\"a\"} 3.85\n"
            "tick_seconds_count{shard=\"a\"} 4\n");
}

TEST(OpsMetrics, UnlabelledHistogramHasOnlyTheLeLabel) {
  Registry r;
  auto* h = *r.add_histogram("h", "H", {1});
  h->observe(2);
  EXPECT_EQ(r.render(),
            "# HELP h H\n# TYPE h histogram\n"
            "h_bucket{le=\"1\"} 0\nh_bucket{le=\"+Inf\"} 1\nh_sum 2\nh_count 1\n");
}

TEST(OpsMetrics, SeriesAddedLaterJoinTheirFamily) {
  Registry r;
  *r.add_gauge("a", "A", {{"k", "1"}});
  *r.add_gauge("b", "B");
  (*r.add_gauge("a", "A", {{"k", "2"}}))->set(5);
  EXPECT_EQ(r.render(),
            "# HELP a A\n# TYPE a gauge\na{k=\"1\"} 0\na{k=\"2\"} 5\n"
            "# HELP b B\n# TYPE b gauge\nb 0\n");
}

// The value of the sample whose line starts with `prefix ` in a rendered text (-1 if none).
double sample(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(prefix + " ", 0) == 0) return std::stod(line.substr(prefix.size() + 1));
  }
  return -1;
}

// Updates from one thread while another renders: every scrape is well formed, counters never
// go back, buckets stay cumulative with +Inf equal to the count, and nothing is lost.
TEST(OpsMetrics, UpdatesRacingScrapesStayConsistent) {
  Registry r;
  auto* ticks = *r.add_counter("ticks_total", "T");
  auto* gauge = *r.add_gauge("agents", "A", {{"kind", "virtual"}});
  auto* h = *r.add_histogram("tick_seconds", "S", {0.001, 0.01});
  constexpr int kUpdates = 200'000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (int i = 0; i < kUpdates; ++i) {
      ticks->inc();
      gauge->set(i % 100);
      h->observe((i % 3) * 0.005);
    }
    done = true;
  });
  double last_ticks = 0;
  int scrapes = 0;
  while (!done || scrapes < 3) {
    const std::string text = r.render();
    const double t = sample(text, "ticks_total");
    ASSERT_GE(t, last_ticks);
    last_ticks = t;
    const double b1 = sample(text, "tick_seconds_bucket{le=\"0.001\"}");
    const double b2 = sample(text, "tick_seconds_bucket{le=\"0.01\"}");
    const double inf = sample(text, "tick_seconds_bucket{le=\"+Inf\"}");
    ASSERT_LE(b1, b2);
    ASSERT_LE(b2, inf);
    ASSERT_EQ(inf, sample(text, "tick_seconds_count"));
    ASSERT_GE(sample(text, "agents{kind=\"virtual\"}"), 0);
    ++scrapes;
  }
  writer.join();
  const std::string text = r.render();
  EXPECT_EQ(sample(text, "ticks_total"), kUpdates);
  EXPECT_EQ(sample(text, "tick_seconds_count"), kUpdates);
  // i % 3 == 0 → 0 (le 0.001), 1 → 0.005 (le 0.01), 2 → 0.01 (le 0.01)
  EXPECT_EQ(sample(text, "tick_seconds_bucket{le=\"0.001\"}"), (kUpdates + 2) / 3);
  EXPECT_EQ(sample(text, "tick_seconds_bucket{le=\"0.01\"}"), kUpdates);
}

}  // namespace
