// Grooms: .hair / .tfx I/O (round trips, corrupt input), the shared TressFX
// grooms, procedural determinism, transforms.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "render/groom.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using testing::Append;
using testing::HandMadeHair;
using testing::HandMadeTfx;
using testing::Poke;

// A fresh directory per test, under gtest's temp dir.
class GroomFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("hairceres_") + info->test_suite_name() + "_" + info->name() + "_" +
            std::to_string(static_cast<long long>(::getpid())));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

void WriteBytes(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// Expects `fn` to throw GroomError whose message names `path`.
template <typename Fn>
void ExpectGroomError(Fn fn, const std::string& path, const std::string& fragment = "") {
  try {
    fn();
    ADD_FAILURE() << "no GroomError for " << path;
  } catch (const GroomError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "multi-line message: " << what;
    if (!fragment.empty()) {
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  }
}

// ---------------------------------------------------------------------------
// .hair

TEST_F(GroomFiles, GroomHairWriteReadRoundTrip) {
  FurBallOptions fo;
  fo.num_strands = 300;
  Groom ball = MakeFurBall(fo);
  // Per-point radii, tapering to the tip, to exercise the thickness array.
  ball.radii.resize(ball.num_points());
  for (int s = 0; s < ball.num_strands(); ++s) {
    for (int i = ball.strand_begin(s); i < ball.strand_end(s); ++i) {
      ball.radii[i] = 0.002f * (1.0f - 0.9f * float(i - ball.strand_begin(s)) / float(ball.strand_size(s) - 1));
    }
  }
  // Uneven strand lengths.
  Groom mixed;
  mixed.default_radius = 0.01f;
  mixed.AddStrand({{0, 0, 0}, {1, 0, 0}});
  mixed.AddStrand({{0, 1, 0}, {1, 1, 0}, {2, 1, 1}, {3, 2, 1}});
  const Groom swatch = MakeStraightSwatch();

  for (const Groom* g : {static_cast<const Groom*>(&ball), static_cast<const Groom*>(&mixed), &swatch}) {
    const std::string path = Path("roundtrip.hair");
    SaveHair(*g, path);
    const Groom loaded = LoadHair(path);
    EXPECT_TRUE(loaded == *g);
    EXPECT_EQ(loaded.positions, g->positions);
    EXPECT_EQ(loaded.strand_offsets, g->strand_offsets);
    EXPECT_EQ(loaded.radii, g->radii);
    EXPECT_EQ(loaded.default_radius, g->default_radius);
    EXPECT_TRUE(LoadGroom(path) == *g);
  }
}

TEST_F(GroomFiles, GroomHairReadsHandMadeFile) {
  const std::string path = Path("hand.HAIR");  // extension dispatch is case-insensitive
  WriteBytes(path, HandMadeHair());
  const Groom g = LoadGroom(path);
  ASSERT_EQ(g.num_strands(), 2);
  ASSERT_EQ(g.num_points(), 5);
  EXPECT_EQ(g.strand_size(0), 3);
  EXPECT_EQ(g.strand_size(1), 2);
  EXPECT_EQ(g.point(4), Eigen::Vector3f(4, 8, -4));
  ASSERT_EQ(g.radii.size(), 5u);
  EXPECT_FLOAT_EQ(g.radii[2], 0.15f);
  EXPECT_FLOAT_EQ(g.default_radius, 0.25f);
}

TEST_F(GroomFiles, GroomHairDefaultSegmentsWithoutArrays) {
  std::vector<unsigned char> b = HandMadeHair();
  // Only a points array: every strand has default_segments = 2, so the two
  // strands need 6 points.
  Poke<uint32_t>(&b, 12, 0x2);
  b.resize(128);
  for (int i = 0; i < 6; ++i) {
    for (int k = 0; k < 3; ++k) Append<float>(&b, float(i + k));
  }
  Poke<uint32_t>(&b, 8, 6);
  const std::string path = Path("defaults.hair");
  WriteBytes(path, b);
  const Groom g = LoadHair(path);
  EXPECT_EQ(g.num_strands(), 2);
  EXPECT_EQ(g.strand_size(1), 3);
  EXPECT_TRUE(g.radii.empty());
  EXPECT_FLOAT_EQ(g.default_radius, 0.25f);

  Poke<uint32_t>(&b, 8, 5);
  WriteBytes(path, b);
  ExpectGroomError([&] { LoadHair(path); }, path, "header says 5");
}

TEST_F(GroomFiles, GroomHairCorruptFilesThrow) {
  const std::vector<unsigned char> good = HandMadeHair();
  const std::string path = Path("bad.hair");

  // Truncation anywhere: empty, inside the magic, inside the header, inside
  // each array, one byte short.
  for (size_t size : {size_t{0}, size_t{3}, size_t{40}, size_t{127}, size_t{128}, size_t{131}, size_t{150},
                      size_t{200}, good.size() - 1}) {
    WriteBytes(path, std::vector<unsigned char>(good.begin(), good.begin() + size));
    ExpectGroomError([&] { LoadHair(path); }, path);
  }
  auto corrupt = [&](auto poke, const std::string& fragment) {
    std::vector<unsigned char> b = good;
    poke(&b);
    WriteBytes(path, b);
    ExpectGroomError([&] { LoadHair(path); }, path, fragment);
  };
  corrupt([](auto* b) { (*b)[3] = 'X'; }, "magic");
  corrupt([](auto* b) { Poke<uint32_t>(b, 4, 0); }, "zero strands");
  corrupt([](auto* b) { Poke<uint32_t>(b, 8, 0xFFFFFFFFu); }, "");            // point count absurd
  corrupt([](auto* b) { Poke<uint32_t>(b, 8, 1000); }, "exceed file size");  // counts exceed file
  corrupt([](auto* b) { Poke<uint32_t>(b, 4, 0xFFFFFFFFu); }, "strands but only 5 points");
  // Found by fuzz_hair: without a segments array, 4e9 strands once made the
  // loader allocate 16 GB before comparing the counts.
  corrupt([](auto* b) { Poke<uint32_t>(b, 4, 0xFFFF0002u), Poke<uint32_t>(b, 12, 0x2u); }, "strands but only");
  corrupt([](auto* b) { Poke<uint32_t>(b, 12, 0x80000002u); }, "flag");
  corrupt([](auto* b) { Poke<uint32_t>(b, 12, 0x1u); }, "no points");
  corrupt([](auto* b) { Poke<uint16_t>(b, 128, 3); }, "header says 5");  // segments disagree
  corrupt([](auto* b) { Poke<float>(b, 132 + 4, std::numeric_limits<float>::quiet_NaN()); }, "non-finite");
  corrupt([](auto* b) { Poke<float>(b, 132 + 8, std::numeric_limits<float>::infinity()); }, "non-finite");
  corrupt([](auto* b) { Poke<float>(b, 132 + 60, -1.0f); }, "radius");  // negative thickness
}

TEST_F(GroomFiles, GroomLoadErrors) {
  ExpectGroomError([&] { LoadGroom(Path("missing.hair")); }, Path("missing.hair"), "no such file");
  const std::string obj = Path("strands.obj");
  WriteBytes(obj, {1, 2, 3});
  ExpectGroomError([&] { LoadGroom(obj); }, obj, "extension");
  ExpectGroomError([&] { LoadGroom(Path("noext")); }, Path("noext"), "extension");
}

TEST_F(GroomFiles, GroomHairWriterRejectsInvalidGrooms) {
  const std::string path = Path("out.hair");
  Groom empty;
  ExpectGroomError([&] { SaveHair(empty, path); }, path, "zero strands");
  Groom nan = MakeStraightSwatch();
  nan.positions[7] = std::numeric_limits<float>::quiet_NaN();
  ExpectGroomError([&] { SaveHair(nan, path); }, path, "non-finite");
  Groom long_strand;
  long_strand.AddStrand(std::vector<Eigen::Vector3f>(70000, Eigen::Vector3f::Zero()));
  ExpectGroomError([&] { SaveHair(long_strand, path); }, path, "65535");
}

// ---------------------------------------------------------------------------
// .tfx

TEST_F(GroomFiles, GroomTfxReadsHandMadeFile) {
  const std::string path = Path("small.tfx");
  WriteBytes(path, HandMadeTfx(3, 4));
  const Groom g = LoadGroom(path);
  EXPECT_EQ(g.num_strands(), 3);
  EXPECT_EQ(g.num_points(), 12);
  EXPECT_EQ(g.point(7), Eigen::Vector3f(1, 3, 0.5f));
  EXPECT_TRUE(g.radii.empty());
  EXPECT_FLOAT_EQ(g.default_radius, kDefaultTfxRadius);
  EXPECT_FLOAT_EQ(LoadTfx(path, 0.5f).default_radius, 0.5f);
}

// The in-memory parsers (the fuzz targets' entry points) are the loaders.
TEST_F(GroomFiles, ParsersFromMemoryMatchTheLoaders) {
  const std::string hair = Path("small.hair"), tfx = Path("small.tfx");
  WriteBytes(hair, HandMadeHair());
  WriteBytes(tfx, HandMadeTfx(3, 4));
  EXPECT_EQ(ParseHair(HandMadeHair(), "memory"), LoadHair(hair));
  EXPECT_EQ(ParseTfx(HandMadeTfx(3, 4), "memory", 0.25f), LoadTfx(tfx, 0.25f));
  std::vector<unsigned char> truncated = HandMadeHair();
  truncated.resize(130);
  ExpectGroomError([&] { ParseHair(truncated, "memory"); }, "memory", "truncated");
  ExpectGroomError([&] { ParseTfx({}, "memory"); }, "memory", "truncated");
}

TEST_F(GroomFiles, GroomTfxCorruptFilesThrow) {
  const std::vector<unsigned char> good = HandMadeTfx(3, 4);
  const std::string path = Path("bad.tfx");
  for (size_t size : {size_t{0}, size_t{4}, size_t{159}, size_t{160}, size_t{200}, good.size() - 1}) {
    WriteBytes(path, std::vector<unsigned char>(good.begin(), good.begin() + size));
    ExpectGroomError([&] { LoadTfx(path); }, path);
  }
  auto corrupt = [&](auto poke, const std::string& fragment) {
    std::vector<unsigned char> b = good;
    poke(&b);
    WriteBytes(path, b);
    ExpectGroomError([&] { LoadGroom(path); }, path, fragment);
  };
  corrupt([](auto* b) { Poke<float>(b, 0, std::numeric_limits<float>::quiet_NaN()); }, "version");
  corrupt([](auto* b) { Poke<uint32_t>(b, 0, 0xDEADBEEFu); }, "version");
  corrupt([](auto* b) { Poke<uint32_t>(b, 4, 0); }, "zero strands");
  corrupt([](auto* b) { Poke<uint32_t>(b, 8, 1); }, "vertices per strand");
  corrupt([](auto* b) { Poke<uint32_t>(b, 4, 1000); }, "exceed file size");
  // 2^32-1 strands x 2^16 vertices x 16 bytes: overflows 32 bits, not 64.
  corrupt([](auto* b) { Poke<uint32_t>(b, 4, 0xFFFFFFFFu), Poke<uint32_t>(b, 8, 65536u); }, "");
  corrupt([](auto* b) { Poke<uint32_t>(b, 12, 16); }, "overlap");
  corrupt([](auto* b) { Poke<uint32_t>(b, 12, 0xFFFFFFF0u); }, "exceed file size");
  corrupt([](auto* b) { Poke<uint32_t>(b, 24, 1u << 30); }, "outside the file");
  corrupt([](auto* b) { Poke<float>(b, 160 + 16 * 5 + 4, std::numeric_limits<float>::infinity()); }, "non-finite");
  ExpectGroomError([&] { LoadTfx(Path("small.tfx"), 0.0f); }, Path("small.tfx"), "radius");
}

// The three shared TressFX grooms load with the counts of their README.
TEST(GroomSharedData, TfxCountsMatchReadme) {
  const fs::path dir = fs::path(HAIRCERES_SHARED_DATA_DIR) / "hair";
  struct Expected {
    const char* file;
    int strands, points_per_strand;
  };
  const Expected expected[] = {
      {"SintelHairOriginal-sintel_hair.16points.tfx", 11400, 16},
      {"GEO-sintel_hair_emit.001-sintel_hair.tfx", 228, 32},
      {"Ratboy_mohawk.tfx", 2228, 32},
  };
  int found = 0;
  for (const Expected& e : expected) {
    const fs::path path = dir / e.file;
    if (!fs::exists(path)) continue;
    ++found;
    const Groom g = LoadGroom(path.string());
    EXPECT_EQ(g.num_strands(), e.strands) << e.file;
    EXPECT_EQ(g.num_points(), e.strands * e.points_per_strand) << e.file;
    for (int s = 0; s < g.num_strands(); ++s) ASSERT_EQ(g.strand_size(s), e.points_per_strand) << e.file;
    EXPECT_TRUE(g.Validate().empty());
  }
  if (found == 0) GTEST_SKIP() << "no shared grooms in " << dir;
}

TEST(GroomSharedData, SintelBoundsMatchReadme) {
  const fs::path path = fs::path(HAIRCERES_SHARED_DATA_DIR) / "hair" / "SintelHairOriginal-sintel_hair.16points.tfx";
  if (!fs::exists(path)) GTEST_SKIP() << "absent: " << path;
  const Groom g = LoadGroom(path.string());
  const Eigen::AlignedBox3f box = g.Bounds(/*include_radius=*/false);
  EXPECT_NEAR(box.min().x(), -0.116f, 1e-3f);
  EXPECT_NEAR(box.max().x(), 0.103f, 1e-3f);
  EXPECT_NEAR(box.min().y(), 1.396f, 1e-3f);
  EXPECT_NEAR(box.max().y(), 1.675f, 1e-3f);
  EXPECT_NEAR(box.min().z(), -0.130f, 1e-3f);
  EXPECT_NEAR(box.max().z(), 0.133f, 1e-3f);
  std::vector<float> lengths;
  for (int s = 0; s < g.num_strands(); ++s) lengths.push_back(g.StrandLength(s));
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  EXPECT_NEAR(lengths[lengths.size() / 2], 0.10f, 0.01f);
}

// ---------------------------------------------------------------------------
// Procedural grooms

bool SameBytes(const Groom& a, const Groom& b) {
  return a.positions.size() == b.positions.size() &&
         std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(float)) == 0 &&
         a.strand_offsets == b.strand_offsets && a.radii == b.radii &&
         std::memcmp(&a.default_radius, &b.default_radius, sizeof(float)) == 0;
}

TEST(GroomProcedural, SameSeedSameBytesDifferentSeedsDiffer) {
  StraightSwatchOptions so;
  FurBallOptions fo;
  fo.num_strands = 1000;
  EXPECT_TRUE(SameBytes(MakeStraightSwatch(so), MakeStraightSwatch(so)));
  EXPECT_TRUE(SameBytes(MakeFurBall(fo), MakeFurBall(fo)));
  StraightSwatchOptions so2 = so;
  so2.seed = 2;
  FurBallOptions fo2 = fo;
  fo2.seed = 2;
  EXPECT_FALSE(SameBytes(MakeStraightSwatch(so), MakeStraightSwatch(so2)));
  EXPECT_FALSE(SameBytes(MakeFurBall(fo), MakeFurBall(fo2)));
}

// Golden values pin the generator, so a change in the RNG or the layout shows
// up as a test failure rather than as silently different experiments. The
// swatch uses no transcendental functions, so its values are exact; the fur
// ball goes through sin/cos, whose last bit may differ between libms.
TEST(GroomProcedural, GoldenValues) {
  const Groom swatch = MakeStraightSwatch();
  EXPECT_EQ(swatch.point(0).x(), -0x1.fefa68p-2f);
  EXPECT_EQ(swatch.point(0).z(), 0x1.3c2c04p-6f);
  EXPECT_EQ(swatch.point(255 * 8).x(), 0x1.fd905cp-2f);
  EXPECT_EQ(swatch.point(0).y(), 0.0f);
  EXPECT_EQ(swatch.point(7).y(), 1.0f);
  const Groom ball = MakeFurBall();
  EXPECT_TRUE(ball.point(0).isApprox(Eigen::Vector3f(-0.098567456f, -0.0389531069f, -0.333567262f), 1e-5f));
  EXPECT_TRUE(ball.point(15).isApprox(Eigen::Vector3f(-0.151591644f, -0.0603176206f, -0.442458153f), 1e-5f));
}

TEST(GroomProcedural, StraightSwatchShape) {
  StraightSwatchOptions o;
  const Groom g = MakeStraightSwatch(o);
  EXPECT_TRUE(g.Validate().empty());
  EXPECT_EQ(g.num_strands(), o.num_strands);
  EXPECT_EQ(g.num_points(), o.num_strands * o.points_per_strand);
  EXPECT_FLOAT_EQ(g.default_radius, o.radius);
  const Eigen::AlignedBox3f box = g.Bounds(false);
  EXPECT_GE(box.min().x(), -0.5f * o.width - 1e-6f);
  EXPECT_LE(box.max().x(), 0.5f * o.width + 1e-6f);
  EXPECT_FLOAT_EQ(box.min().y(), 0.0f);
  EXPECT_FLOAT_EQ(box.max().y(), o.length);
  EXPECT_LE(box.sizes().z(), o.depth);
  for (int s = 0; s < g.num_strands(); ++s) {
    const Eigen::Vector3f d = g.point(g.strand_end(s) - 1) - g.point(g.strand_begin(s));
    EXPECT_NEAR(d.normalized().y(), 1.0f, 1e-6f);
    EXPECT_NEAR(g.StrandLength(s), o.length, 1e-5f);
  }
}

TEST(GroomProcedural, FurBallShape) {
  FurBallOptions o;
  const Groom g = MakeFurBall(o);
  EXPECT_TRUE(g.Validate().empty());
  EXPECT_EQ(g.num_strands(), o.num_strands);
  double mean_tip_height = 0.0;
  for (int s = 0; s < g.num_strands(); ++s) {
    // Roots on the sphere; strands grow outward; curl makes them longer than
    // their root-to-tip distance.
    EXPECT_NEAR(g.point(g.strand_begin(s)).norm(), o.sphere_radius, 1e-5f);
    const float tip = g.point(g.strand_end(s) - 1).norm();
    EXPECT_GT(tip, o.sphere_radius);
    mean_tip_height += tip - o.sphere_radius;
  }
  mean_tip_height /= g.num_strands();
  EXPECT_GT(mean_tip_height, 0.7 * o.length);
  EXPECT_LT(mean_tip_height, 1.1 * o.length);

  // No curl and no clumping: straight radial strands of the given length.
  FurBallOptions straight = o;
  straight.curl = 0.0f;
  straight.clumping = 0.0f;
  straight.length_jitter = 0.0f;
  const Groom s = MakeFurBall(straight);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3f root = s.point(s.strand_begin(k)), tip = s.point(s.strand_end(k) - 1);
    EXPECT_NEAR((tip - root).norm(), o.length, 1e-5f);
    EXPECT_NEAR((tip - root).normalized().dot(root.normalized()), 1.0f, 1e-5f);
  }
}

// ---------------------------------------------------------------------------
// Transforms and bounds

TEST(GroomTransform, MatrixAgreesWithScaleTranslate) {
  FurBallOptions fo;
  fo.num_strands = 50;
  Groom a = MakeFurBall(fo);
  Groom b = a;
  a.ScaleTranslate(2.0f, Eigen::Vector3f(1, 2, 3));
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.topLeftCorner<3, 3>() *= 2.0f;
  m.topRightCorner<3, 1>() = Eigen::Vector3f(1, 2, 3);
  b.Transform(m);
  ASSERT_EQ(a.num_points(), b.num_points());
  for (int i = 0; i < a.num_points(); ++i) EXPECT_TRUE(a.point(i).isApprox(b.point(i), 1e-6f));
  EXPECT_FLOAT_EQ(a.default_radius, 2.0f * fo.radius);
  EXPECT_NEAR(b.default_radius, 2.0f * fo.radius, 1e-7f);

  // A rotation keeps radii and rotates the bounds' centre.
  Groom c = MakeStraightSwatch();
  const float r = c.default_radius;
  Eigen::Matrix4f rot = Eigen::Matrix4f::Identity();
  rot.topLeftCorner<3, 3>() = Eigen::AngleAxisf(0.5f * 3.14159265f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  c.Transform(rot);
  EXPECT_NEAR(c.default_radius, r, 1e-7f);
  EXPECT_NEAR(c.point(c.strand_end(0) - 1).x(), c.point(0).x() - 1.0f, 1e-5f);  // +y -> -x
}

TEST(GroomTransform, BoundsIncludeRadius) {
  Groom g;
  g.default_radius = 0.1f;
  g.AddStrand({{0, 0, 0}, {1, 2, 3}});
  const Eigen::AlignedBox3f tight = g.Bounds(false);
  EXPECT_EQ(tight.min(), Eigen::Vector3f(0, 0, 0));
  EXPECT_EQ(tight.max(), Eigen::Vector3f(1, 2, 3));
  const Eigen::AlignedBox3f fat = g.Bounds();
  EXPECT_TRUE(fat.min().isApprox(Eigen::Vector3f(-0.1f, -0.1f, -0.1f)));
  EXPECT_TRUE(fat.max().isApprox(Eigen::Vector3f(1.1f, 2.1f, 3.1f)));
  EXPECT_TRUE(Groom().Bounds().isEmpty());
  EXPECT_FALSE(Groom().Validate().empty());
}

TEST(GroomTransform, AddStrandMixesDefaultAndPerPointRadii) {
  Groom g;
  g.default_radius = 0.5f;
  g.AddStrand({{0, 0, 0}, {0, 1, 0}});
  EXPECT_TRUE(g.radii.empty());
  g.AddStrand({{1, 0, 0}, {1, 1, 0}}, {0.1f, 0.2f});
  ASSERT_EQ(g.radii.size(), 4u);
  EXPECT_EQ(g.radius(0), 0.5f);
  EXPECT_EQ(g.radius(3), 0.2f);
  g.AddStrand({{2, 0, 0}, {2, 1, 0}});
  EXPECT_EQ(g.radius(5), 0.5f);
  EXPECT_TRUE(g.Validate().empty());
  EXPECT_EQ(g.num_segments(), 3);
}

}  // namespace
}  // namespace hairceres
