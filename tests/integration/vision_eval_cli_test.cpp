// throng-eval as scripts call it: the JSON keys of the interface, the foreground keys,
// exit codes for bad arguments and bad sources.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"

namespace {

struct EvalRun {
  int code = -1;
  std::string out;
};

EvalRun eval(const std::string& args) {
  const throng::test::CommandResult r =
      throng::test::run_command(std::string(THRONG_EVAL_EXE) + " " + args);
  return {r.exit_code, r.out};
}

}  // namespace

TEST(VisionEvalCli, JsonHasTheInterfaceKeys) {
  const EvalRun r = eval(
      "--source synthetic:people=5,seed=2,frames=80 --frames 60 --detector blobs "
      "--config " THRONG_SOURCE_DIR "/content/vision/default.json --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"frames", "precision", "recall", "f1", "mota", "motp", "idf1",
                          "id_switches", "ms_per_frame_median", "ms_per_frame_p99", "stages"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames"], 60);
  for (const char* stage : {"capture", "background", "blobs", "tracking", "total"}) {
    EXPECT_TRUE(j["stages"].contains(stage)) << stage;
  }
  EXPECT_FALSE(j.contains("fg_fmeasure"));
  EXPECT_EQ(j["detector"], "blobs");
}

TEST(VisionEvalCli, TheHeadDetectorIsTheDefaultAndAMissingModelExitsTwo) {
  const EvalRun r = eval("--source synthetic:people=5,seed=2,frames=130 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["detector"], "slbp");
  EXPECT_TRUE(j["stages"].contains("heads"));
  // The message (stderr, folded into stdout here) names the file.
  const throng::test::CommandResult missing = throng::test::run_command(
      std::string("{ ") + THRONG_EVAL_EXE +
      " --source synthetic:people=2,frames=5 --detector slbp --model /nonexistent/m.json 2>&1; }");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.out.find("/nonexistent/m.json"), std::string::npos) << missing.out;
}

TEST(VisionEvalCli, ForegroundKeysAreThereEvenWhenNothingIsScored) {
  // 50 frames end inside the 100-frame training: nothing scored, the keys still present.
  const EvalRun r = eval("--foreground --source synthetic:people=3,frames=50 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j.contains("fg_fmeasure"));
  EXPECT_TRUE(j.contains("fg_recovery_frames"));
  EXPECT_EQ(j["fg_scored"], false);
}

TEST(VisionEvalCli, BadArgumentsAndSourcesExitTwo) {
  EXPECT_EQ(eval("--json").code, 2);  // --source missing
  EXPECT_EQ(eval("--source synthetic:people=2 --detector hog").code, 2);
  EXPECT_EQ(eval("--source nosuchscheme:x").code, 2);
  EXPECT_EQ(eval("--source synthetic:people=2,frames=5 --gt /nonexistent/gt.txt").code, 2);
  EXPECT_EQ(eval("--source file:/nonexistent/clip.mp4").code, 2);
}
