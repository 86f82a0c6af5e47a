// SPDX-License-Identifier: GPL-3.0-or-later
// The page's guards: the token, the bounds of the sessions directory, tar archives, the aids.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/base/file_util.h"
#include "device/serve/access.h"
#include "device/serve/preview.h"
#include "device/serve/tar.h"

namespace sherd::serve {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / Cat("sherd_access_", ::getpid(), "_", name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Access, TheTokenIsMadeOnceAndReadableByItsOwnerOnly) {
  const fs::path d = TempDir("token");
  const AccessToken a = LoadOrCreateToken(d / ".token");
  EXPECT_TRUE(a.created);
  EXPECT_EQ(a.value.size(), 64u);
  struct stat st {};
  ASSERT_EQ(::stat((d / ".token").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const AccessToken b = LoadOrCreateToken(d / ".token");
  EXPECT_FALSE(b.created);
  EXPECT_EQ(b.value, a.value);
  EXPECT_NE(LoadOrCreateToken(d / ".other").value, a.value);
  EXPECT_TRUE(Authorised(a.value, "Bearer " + a.value));
  EXPECT_FALSE(Authorised(a.value, "Bearer " + a.value.substr(1)));
  EXPECT_FALSE(Authorised(a.value, "Bearer " + a.value + "0"));
  EXPECT_FALSE(Authorised(a.value, a.value));
  EXPECT_FALSE(Authorised(a.value, ""));
  std::string wrong = a.value;
  wrong.back() = wrong.back() == '0' ? '1' : '0';
  EXPECT_FALSE(Authorised(a.value, "Bearer " + wrong));
  fs::remove_all(d);
}

TEST(Access, NoPathLeavesTheSessions) {
  const fs::path root = TempDir("bounds");
  fs::create_directories(root / "pot" / "views");
  WriteFileAtomically(root / "pot" / "views" / "000.ply", std::string("ply"));
  const fs::path outside = TempDir("outside");
  WriteFileAtomically(outside / "secret", std::string("secret"));
  fs::create_symlink(outside, root / "link");
  fs::create_symlink(outside / "secret", root / "pot" / "secret");
  EXPECT_EQ(InsideSessions(root, "pot", "views/000.ply"), root / "pot" / "views" / "000.ply");
  for (const auto& [name, rel] : std::vector<std::pair<std::string, std::string>>{
           {"..", ""}, {".", ""}, {"pot", "../pot/views/000.ply"}, {"pot", "views/../../x"}, {"pot", "/etc/passwd"},
           {"pot", "views//000.ply"}, {"pot/../..", ""}, {"", ""}, {"link", ""}, {"link", "secret"},
           {"pot", "secret"}, {"pot", ".hidden"}, {"pot", "views\\..\\x"}, {"pot", "%2e%2e/x"},
           {std::string(65, 'a'), ""}}) {
    EXPECT_THROW(
        {
          try {
            InsideSessions(root, name, rel);
          } catch (const Refused& e) {
            EXPECT_EQ(e.status(), 404);
            throw;
          }
        },
        Refused)
        << "\"" << name << "\" + \"" << rel << "\"";
  }
  fs::remove_all(root);
  fs::remove_all(outside);
}

TEST(Access, TarArchivesUnpackWithTarAndAreTheSameEveryTime) {
  const fs::path d = TempDir("tar");
  fs::create_directories(d / "s" / "views");
  WriteFileAtomically(d / "s" / "session.json", std::string("{}\n"));
  WriteFileAtomically(d / "s" / "views" / "000.ply", std::string(1000, 'x'));
  const std::string long_name(90, 'n');
  fs::create_directories(d / "s" / long_name);
  WriteFileAtomically(d / "s" / long_name / (long_name + ".txt"), std::string("deep"));
  fs::create_symlink("/etc/passwd", d / "s" / "link");
  const std::string a = TarOf(d / "s", "s");
  EXPECT_EQ(a, TarOf(d / "s", "s"));
  EXPECT_EQ(a.size() % 512, 0u);
  WriteFileAtomically(d / "s.tar", a);
  fs::create_directories(d / "out");
  ASSERT_EQ(std::system(Cat("tar -xf ", (d / "s.tar").string(), " -C ", (d / "out").string()).c_str()), 0);
  EXPECT_EQ(ReadFileBytes(d / "out" / "s" / "views" / "000.ply").size(), 1000u);
  const auto deep = ReadFileBytes(d / "out" / "s" / long_name / (long_name + ".txt"));
  EXPECT_EQ(std::string(deep.begin(), deep.end()), "deep");
  EXPECT_FALSE(fs::exists(fs::symlink_status(d / "out" / "s" / "link")));
  fs::remove_all(d);
}

TEST(Preview, AidsSeeClippingDarknessAndFocus) {
  cv::Mat frame(200, 200, CV_8U, cv::Scalar(0));
  frame(cv::Rect(50, 50, 100, 100)).setTo(cv::Scalar(100));
  for (int x = 50; x < 150; x += 4) frame(cv::Rect(x, 50, 2, 100)).setTo(cv::Scalar(160));  // sharp stripes
  PreviewStats s = AnalysePreview(frame, 8, 10000);
  EXPECT_NEAR(s.dark, 0.75, 1e-9);
  EXPECT_EQ(s.saturated, 0);
  EXPECT_NEAR(s.lit_p98, 160.0 / 255, 1e-6);
  EXPECT_NEAR(s.suggested_exposure_us, 10000 * 0.85 / (160.0 / 255), 1);
  cv::Mat blurred;
  cv::blur(frame, blurred, cv::Size(5, 5));
  EXPECT_GT(s.sharpness, 3 * AnalysePreview(blurred, 8, 10000).sharpness);
  frame(cv::Rect(60, 60, 20, 20)).setTo(cv::Scalar(255));
  s = AnalysePreview(frame, 8, 10000);
  EXPECT_NEAR(s.saturated, 400.0 / 40000, 1e-9);
  EXPECT_LE(s.suggested_exposure_us, 5000);
  const cv::Mat marked = MarkPreview(frame, 8);
  EXPECT_EQ(marked.at<cv::Vec3b>(70, 70), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(marked.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 96, 0));
  cv::Mat deep(10, 10, CV_16U, cv::Scalar(4095));  // a 12-bit camera, all clipped
  EXPECT_EQ(AnalysePreview(deep, 12, 8000).saturated, 1.0);
}

}  // namespace
}  // namespace sherd::serve
