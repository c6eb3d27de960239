// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/daemon/DaemonConfig.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>

namespace parachute::daemon {
namespace {

namespace fs = std::filesystem;

fs::path tempDir() { return fs::temp_directory_path() / ("parachute-config-" + std::to_string(::getpid())); }

// Removes this process's temporary directory when its tests end (each CTest test is a process).
class TempDirCleanup final : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(tempDir(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kTempDirCleanup = ::testing::AddGlobalTestEnvironment(new TempDirCleanup);

fs::path writeTemp(const std::string& name, const std::string& text) {
  const fs::path dir = tempDir();
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

void expectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << text << "' lacks '" << part << "'";
}

TEST(DaemonConfig, DefaultsAreValidAndArePapersSetUp) {
  DaemonConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_EQ(c.camera.uri, "synthetic:");
  EXPECT_DOUBLE_EQ(c.pipeline.geometry.pixel_size_um, 0.325);
  EXPECT_DOUBLE_EQ(c.pipeline.geometry.channel_size_um, 7.0);
  EXPECT_DOUBLE_EQ(c.pipeline.measurement.steady_x_um, 300.0);
  EXPECT_EQ(c.lcm.url, "udpm://239.255.76.67:7667?ttl=0");
}

TEST(DaemonConfig, TheShippedFileHoldsEveryKeyAndEqualsTheDefaults) {
  DaemonConfig from_file;
  applyFile(from_file, PARACHUTE_DEFAULT_CONFIG);
  EXPECT_EQ(toToml(from_file), toToml(DaemonConfig{}))
      << "daemon/app/parachuted.toml is out of date with the built-in defaults: run "
         "daemon/app/regenerate-config-docs.py BUILD_DIR/daemon/app/parachuted";
  std::ifstream in(PARACHUTE_DEFAULT_CONFIG);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  for (const auto& k : configKeys()) {
    const std::size_t dot = k.name.find('.');
    const std::string key = k.name.substr(dot + 1);
    // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "[" + substr + "]".
    std::string section = "[";
    section.append(k.name, 0, dot).append("]");
    expectContains(text, section);
    expectContains(text, key + " = ");
  }
}

TEST(DaemonConfig, WrittenTomlReadsBackToTheSameConfiguration) {
  DaemonConfig c;
  c.camera.uri = "tiff:run \"3\".tif";
  c.camera.exposure_us = 40.0;
  c.pipeline.geometry.entrance_x_px = 12.5;
  c.pipeline.segmentation.polarity = pipeline::Polarity::dark;
  c.lcm.enabled = false;
  c.sinks.hist_bins = 17;
  const fs::path p = writeTemp("roundtrip.toml", toDocumentedToml(c));
  DaemonConfig back;
  applyFile(back, p);
  EXPECT_EQ(toToml(back), toToml(c));
  EXPECT_EQ(back.camera.uri, c.camera.uri);
  ASSERT_TRUE(back.pipeline.geometry.entrance_x_px.has_value());
  EXPECT_DOUBLE_EQ(*back.pipeline.geometry.entrance_x_px, 12.5);
}

TEST(DaemonConfig, AnUnknownKeyNamesTheFileAndTheKey) {
  const fs::path p = writeTemp("typo.toml", "[geometry]\npixle_size_um = 0.3\n");
  DaemonConfig c;
  const std::string e = errorOf([&] { applyFile(c, p); });
  expectContains(e, p.string());
  expectContains(e, "unknown key 'geometry.pixle_size_um'");
  const fs::path q = writeTemp("section.toml", "[geomtery]\npixel_size_um = 0.3\n");
  expectContains(errorOf([&] { applyFile(c, q); }), "unknown key 'geomtery.pixel_size_um'");
  const fs::path r = writeTemp("toplevel.toml", "pixel_size_um = 0.3\n");
  expectContains(errorOf([&] { applyFile(c, r); }), "unknown key 'pixel_size_um'");
}

TEST(DaemonConfig, AValueOfTheWrongTypeNamesTheKey) {
  const fs::path p = writeTemp("type.toml", "[measurement]\nmin_frames = 2.5\n");
  DaemonConfig c;
  const std::string e = errorOf([&] { applyFile(c, p); });
  expectContains(e, p.string());
  expectContains(e, "measurement.min_frames must be an integer, got a float");
  expectContains(errorOf([&] { applyOverride(c, "lcm.enabled=maybe"); }), "lcm.enabled must be true or false");
}

TEST(DaemonConfig, ASyntaxErrorNamesTheFileAndLine) {
  const fs::path p = writeTemp("syntax.toml", "[camera]\nuri = \"synthetic:\"\nexposure_us = = 3\n");
  DaemonConfig c;
  const std::string e = errorOf([&] { applyFile(c, p); });
  expectContains(e, p.string());
  expectContains(e, "line 3");
}

TEST(DaemonConfig, AMissingFileIsAnError) {
  DaemonConfig c;
  expectContains(errorOf([&] { applyFile(c, "/nonexistent/parachuted.toml"); }),
                 "config '/nonexistent/parachuted.toml': file not found");
}

// Each out-of-range value: one line naming the key, the value and where it was set.
struct OutOfRange {
  const char* assignment;
  const char* key;
};
class DaemonConfigOutOfRange : public ::testing::TestWithParam<OutOfRange> {};

TEST_P(DaemonConfigOutOfRange, IsRejectedNamingKeyAndOrigin) {
  DaemonConfig c;
  const fs::path p = writeTemp("range.toml", "");
  {
    // Put the value in a file: the error names the file.
    const std::string a = GetParam().assignment;
    const std::string key = a.substr(0, a.find('='));
    const std::string section = key.substr(0, key.find('.'));
    std::ofstream(p) << "[" << section << "]\n" << key.substr(key.find('.') + 1) << " = " << a.substr(a.find('=') + 1) << "\n";
  }
  applyFile(c, p);
  const std::string e = errorOf([&] { c.validate(); });
  expectContains(e, GetParam().key);
  expectContains(e, p.string());
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  // The same from --set names the option.
  DaemonConfig d;
  applyOverride(d, GetParam().assignment);
  const std::string f = errorOf([&] { d.validate(); });
  expectContains(f, "--set");
  expectContains(f, GetParam().key);
}

INSTANTIATE_TEST_SUITE_P(
    Values, DaemonConfigOutOfRange,
    ::testing::Values(OutOfRange{"geometry.pixel_size_um=0.0", "geometry.pixel_size_um"},
                      OutOfRange{"geometry.pixel_size_um=-0.3", "geometry.pixel_size_um"},
                      OutOfRange{"geometry.channel_size_um=0.0", "geometry.channel_size_um"},
                      OutOfRange{"geometry.channel_size_um=-7.0", "geometry.channel_size_um"},
                      OutOfRange{"measurement.viscosity_mPa_s=0.0", "measurement.viscosity_mPa_s"},
                      OutOfRange{"measurement.steady_x_um=-1.0", "measurement.steady_x_um"},
                      OutOfRange{"camera.roi_width=-5", "camera.roi_width"},
                      OutOfRange{"camera.roi_x=-1", "camera.roi_x"},
                      OutOfRange{"camera.exposure_us=0.0", "camera.exposure_us"},
                      OutOfRange{"camera.pixel_format=\"mono10\"", "camera.pixel_format"},
                      OutOfRange{"camera.trigger=\"sometimes\"", "camera.trigger"},
                      OutOfRange{"output.flush_interval_ms=0", "output.flush_interval_ms"},
                      OutOfRange{"lcm.batch_max_cells=0", "lcm.batch_max_cells"},
                      OutOfRange{"sinks.queue_capacity=1", "sinks.queue_capacity"},
                      OutOfRange{"sinks.trajectory_queue_capacity=8", "sinks.trajectory_queue_capacity"},
                      OutOfRange{"sinks.hist_min_uN_m=0.0", "sinks.hist_min_uN_m"},
                      OutOfRange{"run.duration_s=-1.0", "run.duration_s"},
                      OutOfRange{"run.status_interval_s=0.0", "run.status_interval_s"},
                      OutOfRange{"run.analysis_threads=3", "run.analysis_threads"},
                      OutOfRange{"run.analysis_threads=-1", "run.analysis_threads"}));

TEST(DaemonConfig, OverridesApplyInOrderAndRecordTheirOrigin) {
  const fs::path p = writeTemp("base.toml", "[geometry]\npixel_size_um = 0.5\n[lcm]\nurl = \"memq://\"\n");
  DaemonConfig c;
  applyFile(c, p);
  EXPECT_DOUBLE_EQ(c.pipeline.geometry.pixel_size_um, 0.5);
  applyOverride(c, "geometry.pixel_size_um=0.34");
  EXPECT_DOUBLE_EQ(c.pipeline.geometry.pixel_size_um, 0.34);
  EXPECT_EQ(c.originOf("geometry.pixel_size_um"), "--set");
  EXPECT_EQ(c.originOf("lcm.url"), "config '" + p.string() + "'");
  EXPECT_EQ(c.originOf("camera.uri"), "default");
  // String values keep '=' and '?' and may be quoted or not.
  applyOverride(c, "camera.uri=synthetic:?duration_s=2&seed=7");
  EXPECT_EQ(c.camera.uri, "synthetic:?duration_s=2&seed=7");
  applyOverride(c, "camera.uri=\"tiff:a b.tif\"");
  EXPECT_EQ(c.camera.uri, "tiff:a b.tif");
  applyValue(c, "output.hdf5", "", "--output");
  EXPECT_EQ(c.output.hdf5, "");
  applyOverride(c, "measurement.min_frames=12");
  EXPECT_EQ(c.pipeline.measurement.min_frames, 12);
  applyOverride(c, "segmentation.polarity=dark");
  EXPECT_EQ(c.pipeline.segmentation.polarity, pipeline::Polarity::dark);
  applyOverride(c, "geometry.entrance_x_px=4");  // an integer is a fine float
  EXPECT_DOUBLE_EQ(*c.pipeline.geometry.entrance_x_px, 4.0);
  EXPECT_NO_THROW(c.validate());
}

TEST(DaemonConfig, AMalformedOverrideIsAnError) {
  DaemonConfig c;
  expectContains(errorOf([&] { applyOverride(c, "geometry.pixel_size_um"); }), "expected section.key=value");
  expectContains(errorOf([&] { applyOverride(c, "geometry.nope=1"); }), "unknown key 'geometry.nope'");
  expectContains(errorOf([&] { applyOverride(c, "geometry.pixel_size_um=abc"); }), "must be a number");
  expectContains(errorOf([&] { applyOverride(c, "segmentation.polarity=grey"); }), "must be dark, bright or both");
  applyOverride(c, "run.analysis_split=stages");
  EXPECT_EQ(c.pipeline.analysis_split, pipeline::AnalysisSplit::stages);
  expectContains(errorOf([&] { applyOverride(c, "run.analysis_split=rows"); }), "run.analysis_split = \"rows\": must be frames or stages");
}

TEST(DaemonConfig, CameraSettingsKeepTheCamerasOwnWhereUnset) {
  camera::CameraSettings base;
  base.pixel_format = camera::PixelFormat::mono8;
  base.exposure_us = 100;
  base.roi = {1, 2, 3, 4};
  CameraConfig c;
  EXPECT_FALSE(anyCameraSetting(c));
  c.exposure_us = 40;
  c.roi_width = 640;
  c.trigger = "software";
  EXPECT_TRUE(anyCameraSetting(c));
  const auto s = cameraSettings(c, base);
  EXPECT_DOUBLE_EQ(s.exposure_us, 40);
  EXPECT_EQ(s.pixel_format, camera::PixelFormat::mono8);
  EXPECT_EQ(s.roi.x, 1);
  EXPECT_EQ(s.roi.width, 640);
  EXPECT_EQ(s.trigger, camera::TriggerMode::software);
}

TEST(DaemonConfig, ChoosesTheShippedSurfaceWhenPresentElseTheAnalyticOne) {
  const fs::path dir = writeTemp("x", "").parent_path() / "data";
  fs::remove_all(dir);  // left by an earlier run whose process had the same id
  SurfaceConfig def;
  auto none = chooseSurface(def, {dir});
  EXPECT_TRUE(none.file.empty());
  expectContains(none.description, "analytic");
  fs::create_directories(dir / "surfaces");
  std::ofstream(dir / "surfaces" / "default.h5") << "x";
  EXPECT_EQ(chooseSurface(def, {"/nonexistent", dir}).file, dir / "surfaces" / "default.h5");
  EXPECT_TRUE(chooseSurface(SurfaceConfig{"analytic:"}, {dir}).file.empty());
  EXPECT_EQ(chooseSurface(SurfaceConfig{"my.h5"}, {dir}).file, fs::path("my.h5"));
}

TEST(DaemonConfig, TheSyntheticCameraRendersWithTheDaemonsSurfaceFileAndFitsItsPopulation) {
  const SurfaceChoice file{"/data/surfaces/default.h5", "shipped"};
  const SurfaceChoice analytic{{}, "analytic"};
  EXPECT_EQ(effectiveCameraUri("synthetic:", file), "synthetic:?surface=/data/surfaces/default.h5&population=fit");
  EXPECT_EQ(effectiveCameraUri("synthetic:?duration_s=2", file),
            "synthetic:?duration_s=2&surface=/data/surfaces/default.h5&population=fit");
  EXPECT_EQ(effectiveCameraUri("synthetic:?", file), "synthetic:?surface=/data/surfaces/default.h5&population=fit");
  // mu_gmean_uN_m is kept by the fit; a key the fit would move keeps the population as given.
  EXPECT_EQ(effectiveCameraUri("synthetic:?mu_gmean_uN_m=8", file),
            "synthetic:?mu_gmean_uN_m=8&surface=/data/surfaces/default.h5&population=fit");
  EXPECT_EQ(effectiveCameraUri("synthetic:?eps_mean=1", file), "synthetic:?eps_mean=1&surface=/data/surfaces/default.h5");
  // Left alone: a surface of its own, the analytic surface, other cameras, a path a URI cannot carry.
  EXPECT_EQ(effectiveCameraUri("synthetic:?surface=other.h5", file), "synthetic:?surface=other.h5");
  EXPECT_EQ(effectiveCameraUri("synthetic:", analytic), "synthetic:");
  EXPECT_EQ(effectiveCameraUri("tiff:/x/run.tif", file), "tiff:/x/run.tif");
  EXPECT_EQ(effectiveCameraUri("synthetic:", SurfaceChoice{"/a&b/s.h5", ""}), "synthetic:");
  // A relative surface path becomes absolute (the camera opens it, wherever it runs from).
  std::string expected = "synthetic:?surface=";
  expected.append(fs::absolute("s.h5").string()).append("&population=fit");
  EXPECT_EQ(effectiveCameraUri("synthetic:", SurfaceChoice{"s.h5", ""}), expected);
}

TEST(DaemonConfig, TheShapeCorrectionIsTheSurfacesOwnModelWhenItHasOneElseTheBuiltInOne) {
  const fs::path dir = writeTemp("x", "").parent_path() / "correction";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const SurfaceChoice surface{dir / "mine.h5", "file"};
  pipeline::MeasurementConfig m;
  EXPECT_EQ(shapeCorrectionBeside(surface.file), dir / "mine.shape-correction.json");
  EXPECT_EQ(chooseShapeCorrection(m, surface).file, "");  // none beside it yet
  expectContains(chooseShapeCorrection(m, surface).description, "built-in");
  std::ofstream(dir / "mine.shape-correction.json") << "{}";
  EXPECT_EQ(chooseShapeCorrection(m, surface).file, (dir / "mine.shape-correction.json").string());
  EXPECT_EQ(chooseShapeCorrection(m, SurfaceChoice{{}, "analytic"}).file, "");
  m.shape_correction_file = "builtin";
  EXPECT_EQ(chooseShapeCorrection(m, surface).file, "");
  m.shape_correction_file = "lab.json";
  EXPECT_EQ(chooseShapeCorrection(m, surface).file, "lab.json");
  m.shape_correction = false;
  EXPECT_EQ(chooseShapeCorrection(m, surface).file, "");
  expectContains(chooseShapeCorrection(m, surface).description, "off");
  fs::remove_all(dir);
}

TEST(DaemonConfig, EveryKeyIsDocumentedWithTypeAndDefault) {
  std::set<std::string> names;
  for (const auto& k : configKeys()) {
    EXPECT_TRUE(names.insert(k.name).second) << "duplicate " << k.name;
    EXPECT_FALSE(k.doc.empty()) << k.name;
    EXPECT_FALSE(k.default_text.empty()) << k.name;
    EXPECT_NE(k.name.find('.'), std::string::npos) << k.name;
  }
  EXPECT_GT(names.size(), 60u);
}

}  // namespace
}  // namespace parachute::daemon
