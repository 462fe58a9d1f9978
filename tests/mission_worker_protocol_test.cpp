// The framed protocol between the server and its worker processes, over a real pipe.
#include "mission_worker_protocol.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <string>
#include <thread>

namespace ecaso::worker {
namespace {

struct Pipe {
  int read_end = -1;
  int write_end = -1;
  Pipe() {
    int fds[2];
    if (::pipe(fds) == 0) {
      read_end = fds[0];
      write_end = fds[1];
    }
  }
  ~Pipe() {
    if (read_end >= 0) ::close(read_end);
    if (write_end >= 0) ::close(write_end);
  }
  void CloseWriter() {
    ::close(write_end);
    write_end = -1;
  }
};

TEST(MissionWorkerProtocolTest, AJobSurvivesTheTripWithEveryByteOfItsScenario) {
  MissionJob job;
  // Bytes a text protocol would mangle: NUL, invalid UTF-8, newlines; and larger than a pipe's buffer.
  job.scenario_text = std::string("{\"a\":\0\xff\n", 9) + std::string(300000, 'x');
  job.wall_time_limit_s = 12.5;
  job.want_png = true;
  job.include_image = false;
  job.query = {{"width", "320"}, {"background", "dark"}};
  const std::string frame = EncodeJob(job);
  Pipe pipe;
  std::thread writer([&] { EXPECT_TRUE(WriteAll(pipe.write_end, frame.data(), frame.size())); });
  std::string head, payload;
  ASSERT_EQ(ReadFrame(pipe.read_end, head, payload), FrameStatus::kOk);
  writer.join();
  const auto decoded = DecodeJob(head, payload);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->scenario_text, job.scenario_text);
  EXPECT_EQ(decoded->wall_time_limit_s, 12.5);
  EXPECT_TRUE(decoded->want_png);
  EXPECT_FALSE(decoded->include_image);
  EXPECT_EQ(decoded->query, job.query);
  // Each representation flag travels on its own.
  for (int k = 0; k < 3; ++k) {
    MissionJob flags;
    flags.want_geojson = k == 0;
    flags.want_gif = k == 1;
    flags.want_html = k == 2;
    std::string flags_head, flags_payload;
    const std::string flags_frame = EncodeJob(flags);
    Pipe flags_pipe;
    ASSERT_TRUE(WriteAll(flags_pipe.write_end, flags_frame.data(), flags_frame.size()));
    ASSERT_EQ(ReadFrame(flags_pipe.read_end, flags_head, flags_payload), FrameStatus::kOk);
    const auto back = DecodeJob(flags_head, flags_payload);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->want_geojson, k == 0) << flags_head;
    EXPECT_EQ(back->want_gif, k == 1) << flags_head;
    EXPECT_EQ(back->want_html, k == 2) << flags_head;
  }
}

TEST(MissionWorkerProtocolTest, AnOutcomeSurvivesTheTrip) {
  MissionOutcome outcome;
  outcome.ok = true;
  outcome.content_type = "image/png";
  outcome.body = std::string("\x89PNG\r\n\x1a\n\0\0", 10);
  outcome.mission_status = "completed";
  outcome.solver_seconds = 0.25;
  outcome.solves = 30;
  outcome.failures = 2;
  const std::string frame = EncodeOutcome(outcome);
  std::string head = frame.substr(16, frame.size() - 16 - outcome.body.size());
  const auto decoded = DecodeOutcome(head, frame.substr(frame.size() - outcome.body.size()));
  ASSERT_TRUE(decoded);
  EXPECT_TRUE(decoded->ok);
  EXPECT_EQ(decoded->body, outcome.body);
  EXPECT_EQ(decoded->content_type, "image/png");
  EXPECT_EQ(decoded->mission_status, "completed");
  EXPECT_EQ(decoded->solves, 30);
  EXPECT_EQ(decoded->failures, 2);
}

TEST(MissionWorkerProtocolTest, EndOfFileBetweenFramesIsCleanAndMidFrameIsBroken) {
  {
    Pipe pipe;
    pipe.CloseWriter();
    std::string head, payload;
    EXPECT_EQ(ReadFrame(pipe.read_end, head, payload), FrameStatus::kEndOfFile);
  }
  {
    Pipe pipe;
    const std::string frame = EncodeJob(MissionJob{});
    ASSERT_TRUE(WriteAll(pipe.write_end, frame.data(), frame.size() - 1));
    pipe.CloseWriter();
    std::string head, payload;
    EXPECT_EQ(ReadFrame(pipe.read_end, head, payload), FrameStatus::kBroken);
  }
}

TEST(MissionWorkerProtocolTest, ABadMagicOrAnAbsurdLengthIsRefusedBeforeAnyAllocation) {
  for (const bool bad_magic : {true, false}) {
    std::string frame = EncodeJob(MissionJob{});
    if (bad_magic) {
      frame[0] = 'X';
    } else {
      const std::uint64_t huge = kMaxFramePayloadBytes + 1;
      std::memcpy(frame.data() + 8, &huge, 8);
    }
    Pipe pipe;
    ASSERT_TRUE(WriteAll(pipe.write_end, frame.data(), frame.size()));
    pipe.CloseWriter();
    std::string head, payload;
    EXPECT_EQ(ReadFrame(pipe.read_end, head, payload), FrameStatus::kBroken);
    EXPECT_LT(payload.capacity(), std::size_t{1} << 20);
  }
  EXPECT_FALSE(DecodeJob("not json", ""));
  EXPECT_FALSE(DecodeJob(R"({"wall_time_limit_s": "soon"})", ""));
  EXPECT_FALSE(DecodeOutcome("[]", ""));
}

}  // namespace
}  // namespace ecaso::worker
