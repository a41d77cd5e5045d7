// Image files: EXR round trips (bit-exact, channel names and order), PNG
// tone mapping, luminance conversion, the errors of ReadLuminanceImage, and
// atomic writes that leave nothing behind on failure.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "render/fur_params.h"
#include "render/image_io.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;

class ImageIo : public testing::TempDirTest {
 protected:
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  // The names in the test folder (temporary files included).
  std::vector<std::string> Listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  template <typename Fn>
  static std::string ErrorOf(Fn fn) {
    return testing::ErrorMessageOf<ImageError>(fn);
  }

};

// Deterministic awkward floats: signs, denormals, large and tiny magnitudes.
float TestValue(size_t i) {
  const uint32_t h = static_cast<uint32_t>(i * 2654435761u) ^ 0x5bd1e995u;
  const float base = static_cast<float>(h % 100000) / 997.0f - 50.0f;
  switch (i % 5) {
    case 0: return base;
    case 1: return base * 1e-30f;
    case 2: return std::numeric_limits<float>::denorm_min() * static_cast<float>(h % 1000);
    case 3: return base * 1e30f;
    default: return -base;
  }
}

Image Gradient(int w, int h, double scale) {
  Image image(w, h, {"Y"});
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) image.at(x, y) = static_cast<float>(scale * (x + w * y) / (w * h - 1));
  }
  return image;
}

TEST_F(ImageIo, ExrRoundTripIsBitExactWithNamesInOrder) {
  std::vector<std::string> names(kFurParamNames.begin(), kFurParamNames.end());
  Image image(7, 5, names);
  for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = TestValue(i);
  const std::string path = Path("derivatives.exr");
  WriteImage(path, image);
  const Image back = ReadImage(path);
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.channels, names);  // OpenEXR alone would sort them: g before kappa before l
  ASSERT_EQ(back.pixels.size(), image.pixels.size());
  EXPECT_EQ(std::memcmp(back.pixels.data(), image.pixels.data(), image.pixels.size() * sizeof(float)), 0);
  EXPECT_EQ(Listing(), std::vector<std::string>{"derivatives.exr"});
}

TEST_F(ImageIo, ExrLuminanceChannelIsReadExactly) {
  Image image = Gradient(6, 4, 3.7);
  image.at(2, 1) = 1e-38f;
  const std::string path = Path("y.exr");
  WriteImage(path, image);
  const Image y = ReadLuminanceImage(path, 6, 4);
  EXPECT_EQ(y.channels, std::vector<std::string>{"Y"});
  EXPECT_EQ(y.pixels, image.pixels);
  EXPECT_EQ(ReadLuminanceImage(path, 0, 0).pixels, image.pixels);  // any size
}

TEST_F(ImageIo, ExrRgbIsConvertedWithRec709Weights) {
  Image image(3, 2, {"R", "G", "B", "A"});
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      image.at(x, y, 0) = 0.1f * x;
      image.at(x, y, 1) = 0.2f * y + 0.05f;
      image.at(x, y, 2) = 0.3f + x;
      image.at(x, y, 3) = -1.0f;  // alpha is ignored, even when negative
    }
  }
  const std::string path = Path("rgb.exr");
  WriteImage(path, image);
  const Image y = ReadLuminanceImage(path, 3, 2);
  for (int py = 0; py < 2; ++py) {
    for (int px = 0; px < 3; ++px) {
      const double expected =
          0.2126 * image.at(px, py, 0) + 0.7152 * image.at(px, py, 1) + 0.0722 * image.at(px, py, 2);
      EXPECT_NEAR(y.at(px, py), expected, 1e-7) << px << "," << py;
    }
  }
}

TEST_F(ImageIo, ExrYChannelWinsOverOthers) {
  Image image(2, 2, {"R", "G", "B", "Y"});
  for (int i = 0; i < 4; ++i) {
    image.pixels[4 * i + 3] = 0.5f + i;
    image.pixels[4 * i + 0] = 9.0f;
  }
  WriteImage(Path("ry.exr"), image);
  const Image y = ReadLuminanceImage(Path("ry.exr"), 2, 2);
  EXPECT_EQ(y.pixels, (std::vector<float>{0.5f, 1.5f, 2.5f, 3.5f}));
}

TEST_F(ImageIo, PngIsToneMappedSrgb8) {
  const Image image = Gradient(16, 8, 1.3);  // the top values clip
  const std::string path = Path("y.png");
  WriteImage(path, image);

  // The stored bytes, read raw through OpenImageIO.
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
  EXPECT_EQ(in->spec().nchannels, 1);
  std::vector<unsigned char> bytes(16 * 8);
  ASSERT_TRUE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT8, bytes.data()));
  in->close();
  for (size_t i = 0; i < bytes.size(); ++i) {
    const double v = std::min(1.0, static_cast<double>(image.pixels[i]));
    EXPECT_EQ(bytes[i], std::lround(255.0 * SrgbEncode(v))) << i;
  }

  // Read back as luminance: sRGB decoded, within the 8-bit quantisation.
  const Image y = ReadLuminanceImage(path, 16, 8);
  for (size_t i = 0; i < bytes.size(); ++i) {
    EXPECT_NEAR(y.pixels[i], SrgbDecode(bytes[i] / 255.0), 1e-6) << i;
    EXPECT_NEAR(y.pixels[i], std::min(1.0f, image.pixels[i]), 0.005) << i;
  }
  // ReadImage gives the encoded values.
  const Image raw = ReadImage(path);
  for (size_t i = 0; i < bytes.size(); ++i) EXPECT_FLOAT_EQ(raw.pixels[i], bytes[i] / 255.0f);
}

TEST_F(ImageIo, PngExposureAndRgb) {
  Image image(2, 1, {"R", "G", "B"});
  image.pixels = {0.25f, 0.125f, 0.0f, 0.01f, 0.02f, -1.0f};
  ImageWriteOptions options;
  options.exposure = 4.0;
  const std::string path = Path("rgb.png");
  WriteImage(path, image, options);
  const Image raw = ReadImage(path);
  ASSERT_EQ(raw.num_channels(), 3);
  EXPECT_EQ(raw.pixels[0], 1.0f);                                          // 4 * 0.25
  EXPECT_FLOAT_EQ(raw.pixels[1], std::lround(255 * SrgbEncode(0.5)) / 255.0f);  // 4 * 0.125
  EXPECT_EQ(raw.pixels[5], 0.0f);                                          // negative clamps to 0
  const Image y = ReadLuminanceImage(path, 2, 1);
  const double expected = 0.2126 * SrgbDecode(raw.pixels[0]) + 0.7152 * SrgbDecode(raw.pixels[1]) +
                          0.0722 * SrgbDecode(raw.pixels[2]);
  EXPECT_NEAR(y.pixels[0], expected, 1e-6);
}

TEST_F(ImageIo, PngAlphaIsStoredAsIs) {
  Image image(2, 1, {"R", "G", "B", "A"});
  image.pixels = {0.5f, 0.2f, 0.1f, 0.5f, 0.3f, 0.3f, 0.3f, 0.0f};
  const std::string path = Path("rgba.png");
  WriteImage(path, image);
  const Image raw = ReadImage(path);
  ASSERT_EQ(raw.num_channels(), 4);
  for (int i = 0; i < 8; ++i) {
    const double expected = i % 4 == 3 ? image.pixels[i] : SrgbEncode(image.pixels[i]);
    EXPECT_FLOAT_EQ(raw.pixels[i], std::lround(255 * expected) / 255.0f) << i;
  }
  // Alpha does not weigh the luminance.
  const Image y = ReadLuminanceImage(path, 2, 1);
  EXPECT_NEAR(y.pixels[1], SrgbDecode(raw.pixels[4]), 1e-6);
}

TEST_F(ImageIo, SrgbCurveIsInvertible) {
  for (double v : {0.0, 0.001, 0.0031308, 0.01, 0.2, 0.5, 1.0}) EXPECT_NEAR(SrgbDecode(SrgbEncode(v)), v, 1e-12);
  EXPECT_NEAR(SrgbEncode(0.5), 0.735357, 1e-6);
}

// An integer image written through OpenImageIO with the given colour space
// attribute ("" for none) and bit depth.
void WriteIntegerImage(const std::string& path, const std::vector<double>& values, int w, int h,
                       OIIO::TypeDesc format, const std::string& color_space) {
  OIIO::ImageSpec spec(w, h, 1, format);
  if (!color_space.empty()) spec.attribute("oiio:ColorSpace", color_space);
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(path, spec));
  std::vector<float> pixels(values.begin(), values.end());
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
  out->close();
}

std::string DeclaredColorSpace(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return "?";
  return in->spec().get_string_attribute("oiio:ColorSpace");
}

// 8- and 16-bit PNG and TIFF decode by their declared colour space or the
// view's override; a file that declares none needs the override.
TEST_F(ImageIo, TargetColourSpacesAndTheirOverride) {
  const std::vector<double> encoded = {0.0, 0.2, 0.5, 1.0};
  for (const auto& [name, format] : {std::pair<std::string, OIIO::TypeDesc>{"8.png", OIIO::TypeDesc::UINT8},
                                     {"16.png", OIIO::TypeDesc::UINT16}, {"8.tif", OIIO::TypeDesc::UINT8},
                                     {"16.tif", OIIO::TypeDesc::UINT16}}) {
    SCOPED_TRACE(name);
    const double quantum = format == OIIO::TypeDesc::UINT8 ? 1.0 / 255 : 1.0 / 65535;
    const std::string srgb = Path("srgb" + name), linear = Path("linear" + name);
    WriteIntegerImage(srgb, encoded, 2, 2, format, "sRGB");
    WriteIntegerImage(linear, encoded, 2, 2, format, "Linear");
    const Image a = ReadTargetImage(srgb, 2, 2, TargetColorSpace::kFromFile);
    // OIIO's TIFF writer keeps no "Linear" tag: such a file declares nothing
    // and reads as linear only when the view says so.
    const bool keeps_linear = DeclaredColorSpace(linear) == "Linear";
    const Image b = ReadTargetImage(linear, 2, 2, keeps_linear ? TargetColorSpace::kFromFile : TargetColorSpace::kLinear);
    const Image forced = ReadTargetImage(linear, 2, 2, TargetColorSpace::kSrgb);
    for (size_t i = 0; i < encoded.size(); ++i) {
      EXPECT_NEAR(a.pixels[i], SrgbDecode(encoded[i]), 2 * quantum);
      EXPECT_NEAR(b.pixels[i], encoded[i], quantum);
      EXPECT_NEAR(forced.pixels[i], SrgbDecode(encoded[i]), 2 * quantum);
    }
  }
  // A TIFF that declares nothing: an error naming the file and the key to give.
  const std::string bare = Path("bare.tif");
  WriteIntegerImage(bare, encoded, 2, 2, OIIO::TypeDesc::UINT8, "");
  if (ReadImage(bare).channels.size() == 1) {
    const std::string err = ErrorOf([&] { ReadTargetImage(bare, 2, 2, TargetColorSpace::kFromFile); });
    EXPECT_NE(err.find(bare), std::string::npos) << err;
    EXPECT_NE(err.find("\"color_space\""), std::string::npos) << err;
    EXPECT_NEAR(ReadTargetImage(bare, 2, 2, TargetColorSpace::kLinear).pixels[2], 0.5, 0.003);
  }
  // Float formats are linear whatever the view says.
  WriteImage(Path("f.exr"), Gradient(2, 2, 1.0));
  EXPECT_EQ(ReadTargetImage(Path("f.exr"), 2, 2, TargetColorSpace::kSrgb).pixels, Gradient(2, 2, 1.0).pixels);
}

TEST_F(ImageIo, MasksAndTheirErrors) {
  Image m(3, 2, {"Y"});
  m.at(1, 0) = 1.0f;
  m.at(2, 1) = 0.5f;
  WriteImage(Path("m.png"), m);
  const std::vector<bool> mask = ReadMask(Path("m.png"), 3, 2);
  EXPECT_EQ(mask, (std::vector<bool>{false, true, false, false, false, true}));
  EXPECT_NE(ErrorOf([&] { ReadMask(Path("m.png"), 4, 2); }).find("image is 3x2, expected 4x2"), std::string::npos);
  WriteImage(Path("zero.png"), Image(3, 2, {"Y"}));
  EXPECT_NE(ErrorOf([&] { ReadMask(Path("zero.png"), 3, 2); }).find("no nonzero pixel"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadMask(Path("missing.png"), 3, 2); }).find("no such file"), std::string::npos);
}

TEST_F(ImageIo, SizeMismatchSaysBothSizes) {
  const std::string path = Path("small.exr");
  WriteImage(path, Gradient(5, 3, 1.0));
  const std::string msg = ErrorOf([&] { ReadLuminanceImage(path, 4, 3); });
  EXPECT_EQ(msg, path + ": image is 5x3, expected 4x3");
}

TEST_F(ImageIo, BadPixelsNameTheFirstOne) {
  struct Case {
    float value;
    const char* what;
  };
  for (const Case& c : {Case{std::numeric_limits<float>::quiet_NaN(), "is NaN"},
                        Case{std::numeric_limits<float>::infinity(), "is infinite"},
                        Case{-std::numeric_limits<float>::infinity(), "is infinite"},
                        Case{-0.5f, "is negative"}}) {
    Image image = Gradient(5, 4, 1.0);
    image.at(3, 1) = c.value;
    image.at(1, 2) = c.value;  // later in scan order
    const std::string path = Path("bad.exr");
    WriteImage(path, image);
    const std::string msg = ErrorOf([&] { ReadLuminanceImage(path, 5, 4); });
    EXPECT_NE(msg.find(path + ": pixel (3, 1)"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.what), std::string::npos) << msg;
  }
}

TEST_F(ImageIo, NotAnImage) {
  const std::string junk = Path("junk.exr");
  std::ofstream(junk) << "this is not an image\n";
  std::string msg = ErrorOf([&] { ReadLuminanceImage(junk, 4, 4); });
  EXPECT_EQ(msg.rfind(junk + ": not a readable image", 0), 0u) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;

  const std::string missing = Path("missing.png");
  msg = ErrorOf([&] { ReadLuminanceImage(missing, 4, 4); });
  EXPECT_EQ(msg, missing + ": no such file");

  msg = ErrorOf([&] { ReadImage(dir_.string()); });
  EXPECT_NE(msg.find("is a folder"), std::string::npos) << msg;
}

TEST_F(ImageIo, WriteErrorsNameTheFileAndLeaveNothing) {
  const Image image = Gradient(4, 4, 1.0);

  const std::string no_folder = Path("nope/out.exr");
  std::string msg = ErrorOf([&] { WriteImage(no_folder, image); });
  EXPECT_EQ(msg.rfind(no_folder + ": folder ", 0), 0u) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;

  const std::string bad_ext = Path("out.jpg");
  msg = ErrorOf([&] { WriteImage(bad_ext, image); });
  EXPECT_EQ(msg.rfind(bad_ext + ": unsupported image extension", 0), 0u) << msg;

  Image many(4, 4, std::vector<std::string>(kFurParamNames.begin(), kFurParamNames.end()));
  const std::string png = Path("derivatives.png");
  msg = ErrorOf([&] { WriteImage(png, many); });
  EXPECT_EQ(msg.rfind(png + ": PNG holds 1 to 4 channels", 0), 0u) << msg;

  // The destination is a folder: the temporary file is written, the rename
  // fails, and the temporary file must be gone.
  fs::create_directories(Path("taken.exr"));
  const std::string taken = Path("taken.exr");
  msg = ErrorOf([&] { WriteImage(taken, image); });
  EXPECT_EQ(msg.rfind(taken + ": ", 0), 0u) << msg;
  fs::create_directories(Path("taken.png"));
  msg = ErrorOf([&] { WriteImage(Path("taken.png"), image); });
  EXPECT_FALSE(msg.empty());

  EXPECT_EQ(Listing(), (std::vector<std::string>{"taken.exr", "taken.png"}));
  EXPECT_TRUE(fs::is_empty(Path("taken.exr")));
}

TEST_F(ImageIo, UnwritableFolder) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores directory permissions";
  const fs::path locked = dir_ / "locked";
  fs::create_directories(locked);
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  const std::string path = (locked / "out.exr").string();
  const std::string msg = ErrorOf([&] { WriteImage(path, Gradient(2, 2, 1.0)); });
  fs::permissions(locked, fs::perms::owner_all);
  EXPECT_EQ(msg.rfind(path + ": cannot write", 0), 0u) << msg;
  EXPECT_TRUE(fs::is_empty(locked));
}

TEST_F(ImageIo, OverwriteReplacesTheFile) {
  const std::string path = Path("y.exr");
  WriteImage(path, Gradient(3, 3, 1.0));
  WriteImage(path, Gradient(3, 3, 2.0));
  EXPECT_EQ(ReadLuminanceImage(path, 3, 3).pixels, Gradient(3, 3, 2.0).pixels);
  EXPECT_EQ(Listing(), std::vector<std::string>{"y.exr"});
}

}  // namespace
}  // namespace hairceres
