// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "parachute/camera/SyntheticCamera.hpp"

using namespace parachute::camera;

namespace {

struct Buffer {
  std::vector<std::uint16_t> px;
  FrameSlot slot;
  Buffer(int w, int h) : px(static_cast<std::size_t>(w) * h) {
    slot.pixels = px.data();
    slot.capacity_width = w;
    slot.capacity_height = h;
    slot.stride_px = w;
  }
};

std::unique_ptr<Camera> open(const std::string& text) { return openSyntheticCamera(CameraUri::parse(text)); }

TEST(SyntheticCamera, OpensFromAUriWithItsParameters) {
  auto cam = open("synthetic:?fps=1000&duration_s=0.5&seed=3&paced=false&width=512&height=48&bit_depth=12");
  EXPECT_EQ(cam->info().frame_count, 500);
  EXPECT_FALSE(cam->info().live);
  EXPECT_EQ(cam->info().sensor_width, 512);
  EXPECT_EQ(cam->info().sensor_height, 48);
  EXPECT_DOUBLE_EQ(cam->info().pixel_size_um, 0.325);
  EXPECT_EQ(cam->settings().pixel_format, PixelFormat::mono12);
  auto& synth = dynamic_cast<SyntheticCamera&>(*cam);
  EXPECT_EQ(synth.scene().config().seed, 3u);
  EXPECT_TRUE(open("synthetic:")->info().live);
}

TEST(SyntheticCamera, BadUriParametersAreRefusedNamingTheKey) {
  auto expectError = [](const std::string& uri, const std::string& needle) {
    try {
      open(uri);
      ADD_FAILURE() << uri;
    } catch (const CameraError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(uri), std::string::npos) << e.what();
    }
  };
  expectError("synthetic:?fsp=2000", "fsp");
  expectError("synthetic:?fps=fast", "fps");
  expectError("synthetic:?mu_gsd=0.5", "shear_modulus_gsd");
  expectError("synthetic:?noise=-2", "noise_scale");
  expectError("synthetic:?bit_depth=10", "bit_depth");
  expectError("synthetic:?eps_mean=1.3&eps_sd=0.02", "cannot fit");
  expectError("synthetic:?surface=/nonexistent/surface.h5", "surface");
  expectError("synthetic:?clutter=-1", "clutter");
  expectError("synthetic:?population=auto", "population=auto");
}

TEST(SyntheticCamera, AFittedPopulationIsMovedInsideTheSurfaceAndSaidInTheModel) {
  const auto given = open("synthetic:?duration_s=0.5&paced=false");
  const auto fitted = open("synthetic:?duration_s=0.5&paced=false&population=fit");
  EXPECT_EQ(given->info().model, "Parachute synthetic camera");
  EXPECT_NE(fitted->info().model.find("population fitted to surface 'analytic-demo'"), std::string::npos)
      << fitted->info().model;
  const auto& g = dynamic_cast<SyntheticCamera&>(*given).scene().config();
  const auto& f = dynamic_cast<SyntheticCamera&>(*fitted).scene().config();
  EXPECT_EQ(f.shear_modulus_gmean_uN_m, g.shear_modulus_gmean_uN_m);
  EXPECT_NE(f.confinement_mean, g.confinement_mean);  // moved: the default reaches 1.235, wider than fits
  EXPECT_NE(f.cell_velocity_max_mm_s, g.cell_velocity_max_mm_s);
  EXPECT_NE(fitted->info().model.find(parachute::synthetic::describePopulation(f)), std::string::npos);
}

TEST(SyntheticCamera, GrabDeliversFramesWithIncreasingIdsAndTimestampsUntilTheSceneEnds) {
  auto cam = open("synthetic:?fps=2000&duration_s=0.02&paced=false&width=256");
  cam->start();
  Buffer b(256, 64);
  std::uint64_t expected_id = 0;
  FrameStatus st;
  while ((st = cam->grab(b.slot, std::chrono::milliseconds(100))) == FrameStatus::ok) {
    EXPECT_EQ(b.slot.info.frame_id, expected_id);
    EXPECT_EQ(b.slot.info.timestamp_ns, static_cast<std::int64_t>(expected_id) * 500'000);
    EXPECT_EQ(b.slot.info.width, 256);
    EXPECT_EQ(b.slot.info.height, 64);
    ++expected_id;
  }
  EXPECT_EQ(st, FrameStatus::end_of_stream);
  EXPECT_EQ(expected_id, 40u);
  cam->stop();
}

TEST(SyntheticCamera, FrameTooLargeForTheSlotIsReportedCorrupt) {
  auto cam = open("synthetic:?duration_s=0.01&paced=false");
  cam->start();
  Buffer b(100, 64);
  EXPECT_EQ(cam->grab(b.slot, std::chrono::milliseconds(10)), FrameStatus::corrupt);
}

TEST(SyntheticCamera, ConfigureChecksRangesAndNamesTheCamera) {
  auto cam = open("synthetic:?duration_s=0.1&paced=false");
  CameraSettings s = cam->settings();
  s.exposure_us = 80000;
  try {
    cam->configure(s);
    FAIL();
  } catch (const CameraError& e) {
    EXPECT_NE(std::string(e.what()).find("80000"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("synthetic:"), std::string::npos);
  }
  s = cam->settings();
  s.roi = {1000, 0, 1000, 64};
  EXPECT_THROW(cam->configure(s), CameraError);
  s = cam->settings();
  s.trigger = TriggerMode::external_line;
  EXPECT_THROW(cam->configure(s), CameraError);
  s = cam->settings();
  s.frame_rate_hz = 0.0;
  EXPECT_THROW(cam->configure(s), CameraError);
}

TEST(SyntheticCamera, SubRoiAndFrameRateChangeTheFrames) {
  auto cam = open("synthetic:?duration_s=0.1&paced=false");
  CameraSettings s = cam->settings();
  s.roi = {512, 8, 256, 48};
  s.frame_rate_hz = 1000.0;
  s.pixel_format = PixelFormat::mono8;
  cam->configure(s);
  EXPECT_EQ(cam->info().frame_count, 100);
  cam->start();
  Buffer b(256, 48);
  ASSERT_EQ(cam->grab(b.slot, std::chrono::milliseconds(10)), FrameStatus::ok);
  EXPECT_EQ(b.slot.info.format, PixelFormat::mono8);
  for (auto v : b.px) ASSERT_LE(v, 255);
  EXPECT_THROW(cam->configure(s), CameraError);  // not while streaming
  cam->stop();
  const auto truth = dynamic_cast<SyntheticCamera&>(*cam).truth();
  EXPECT_EQ(truth.frame_count, 100);
  EXPECT_EQ(truth.width, 256);
}

TEST(SyntheticCamera, PacedCameraDeliversAboutItsFrameRate) {
  // A loose count, not a timing assertion: 0.25 s at 400 fps is about 100 frames.
  auto cam = open("synthetic:?fps=400&duration_s=10&width=256");
  ASSERT_TRUE(cam->info().live);
  cam->start();
  Buffer b(256, 64);
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(250);
  int ok = 0;
  while (std::chrono::steady_clock::now() < until) {
    ok += cam->grab(b.slot, std::chrono::milliseconds(50)) == FrameStatus::ok;
  }
  const auto& synth = dynamic_cast<SyntheticCamera&>(*cam);
  const auto total = static_cast<double>(synth.framesDelivered() + synth.framesSkipped());
  EXPECT_GT(total, 50.0);
  EXPECT_LT(total, 130.0);
  EXPECT_EQ(static_cast<std::uint64_t>(ok), synth.framesDelivered());
  cam->stop();
}

TEST(SyntheticCamera, SoftwareTriggerReleasesOneFramePerTrigger) {
  auto cam = open("synthetic:?duration_s=1&paced=false&width=128");
  CameraSettings s = cam->settings();
  s.trigger = TriggerMode::software;
  cam->configure(s);
  cam->start();
  Buffer b(128, 64);
  EXPECT_EQ(cam->grab(b.slot, std::chrono::milliseconds(20)), FrameStatus::timeout);
  cam->softwareTrigger();
  cam->softwareTrigger();
  EXPECT_EQ(cam->grab(b.slot, std::chrono::milliseconds(20)), FrameStatus::ok);
  EXPECT_EQ(cam->grab(b.slot, std::chrono::milliseconds(20)), FrameStatus::ok);
  EXPECT_EQ(b.slot.info.frame_id, 1u);
  EXPECT_EQ(cam->grab(b.slot, std::chrono::milliseconds(20)), FrameStatus::timeout);
  cam->stop();
}

TEST(SyntheticCamera, TruthListsTheCellsThatCrossTheView) {
  auto cam = open("synthetic:?duration_s=1&paced=false&clutter=0");
  const auto truth = dynamic_cast<SyntheticCamera&>(*cam).truth();
  int cells = 0;
  for (const auto& o : truth.objects) {
    cells += o.isValidSingleCell();
    EXPECT_LT(o.last_frame, truth.frame_count);
  }
  EXPECT_GT(cells, 20);  // 50 cells/s
  EXPECT_LT(cells, 90);
}

}  // namespace
