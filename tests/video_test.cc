// loopbench video with the real ffmpeg: a few PNG frames become an MP4 (an ISO base media file, starting
// with an ftyp box) that ffprobe reads back with the same frame count. Also the exit codes without ffmpeg
// on PATH (4) and for a directory that does not exist (3). The real-ffmpeg case skips when ffmpeg or
// ffprobe is not installed (scripts/setup.sh installs them).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "loopbench/plots/png.h"

namespace loopbench {
namespace {

std::string Temp(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "/video_test_" + info->name() + "_" + name;
}

std::string FreshDir(const std::string& name) {
  const std::string path = Temp(name);
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
  return path;
}

// Exit status of `env loopbench args` (output into Temp("out") and Temp("err")).
int RunCli(const std::string& args, const std::string& env = "") {
  const std::string command = env + " " + LOOPBENCH_CLI + " " + args + " >" + Temp("out") + " 2>" + Temp("err");
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Standard output of a shell command, or "" when it fails.
std::string Capture(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[256];
  while (fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
  return pclose(pipe) == 0 ? out : "";
}

bool OnPath(const std::string& tool) { return std::system(("command -v " + tool + " >/dev/null").c_str()) == 0; }

// `count` frames of 64 x 48 (a bar that moves to the right) as DIR/frame_00000.png, ...
void WriteFrames(const std::string& dir, int count) {
  for (int k = 0; k < count; ++k) {
    Image image;
    image.width = 64;
    image.height = 48;
    image.rgba.assign(static_cast<size_t>(image.width) * image.height * 4, 255);
    for (int y = 0; y < image.height; ++y)
      for (int x = 8 * k; x < 8 * k + 8; ++x) {
        std::uint8_t* p = &image.rgba[(static_cast<size_t>(y) * image.width + x) * 4];
        p[0] = 200, p[1] = 30, p[2] = 30;
      }
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%05d.png", k);
    WritePng(image, dir + name);
  }
}

TEST(Video, FramesBecomeAnMp4WithTheSameFrameCount) {
  if (!OnPath("ffmpeg") || !OnPath("ffprobe")) GTEST_SKIP() << "ffmpeg or ffprobe not on PATH";
  const std::string dir = FreshDir("frames"), mp4 = Temp("out.mp4");
  std::filesystem::remove(mp4);
  WriteFrames(dir, 6);
  ASSERT_EQ(RunCli("video " + dir + " " + mp4 + " --fps 5"), 0);
  ASSERT_TRUE(std::filesystem::exists(mp4));
  std::ifstream in(mp4, std::ios::binary);
  char head[8] = {};
  in.read(head, sizeof head);
  EXPECT_EQ(std::string(head + 4, 4), "ftyp");  // box size (4 bytes), then the type of the first box
  const std::string frames = Capture("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                     "stream=nb_read_frames -of csv=p=0 " + mp4);
  EXPECT_EQ(frames, "6\n");
}

TEST(Video, WithoutFfmpegOnPathExitsFour) {
  const std::string dir = FreshDir("frames"), empty = FreshDir("empty_bin");
  WriteFrames(dir, 2);
  EXPECT_EQ(RunCli("video " + dir + " " + Temp("out.mp4"), "PATH=" + empty), 4);
}

TEST(Video, MissingDirectoryExitsThree) {
  EXPECT_EQ(RunCli("video " + Temp("no_such_dir") + " " + Temp("out.mp4")), 3);
}

}  // namespace
}  // namespace loopbench
