// Image files through OpenImageIO: float EXR for renders, targets and
// derivative images, tone-mapped 8-bit PNG for looking at them.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace hairceres {

// Thrown on any I/O failure; the message is one line "<file>: <problem>".
class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Interleaved float pixels, row-major from the top-left corner:
// pixels[(y * width + x) * channels.size() + c].
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::string> channels;  // e.g. {"Y"}, or the ten fur parameter names
  std::vector<float> pixels;

  Image() = default;
  // Zero-filled.
  Image(int width, int height, std::vector<std::string> channels);

  int num_channels() const { return static_cast<int>(channels.size()); }
  size_t index(int x, int y, int c = 0) const {
    return (static_cast<size_t>(y) * width + x) * channels.size() + c;
  }
  float& at(int x, int y, int c = 0) { return pixels[index(x, y, c)]; }
  float at(int x, int y, int c = 0) const { return pixels[index(x, y, c)]; }
  // width, height >= 1, at least one channel, pixels.size() matches.
  bool IsValid() const;
};

struct ImageWriteOptions {
  // PNG only: linear scale applied before the sRGB curve (2^stops).
  double exposure = 1.0;
};

// Writes by extension (case-insensitive):
//   .exr  32-bit float channels with the image's names, zip compression
//         (lossless). The channel order is also stored in the header
//         attribute "hairceres:channels", since OpenEXR itself sorts channels
//         by name; ReadImage restores it.
//   .png  8 bits per channel, for 1 (grey), 2 (grey, alpha), 3 (RGB) or 4
//         (RGBA) channels; other counts throw. Colour channels are tone-mapped
//         v = clamp(exposure * x, 0, 1), then the sRGB curve
//         s = 12.92 v (v <= 0.0031308), 1.055 v^(1/2.4) - 0.055 (otherwise),
//         stored as round(255 s); alpha is clamp(x, 0, 1) * 255, rounded.
// The file is written under a temporary name in the same folder and renamed
// over `path`, so readers never see a partial file and nothing is left behind
// on failure. Throws ImageError (missing folder, unwritable, unsupported
// extension or channel count). CHECKs image.IsValid().
void WriteImage(const std::string& path, const Image& image, const ImageWriteOptions& options = {});

// All channels of subimage 0 as floats, with their names, in the order they
// were written (EXR files from WriteImage) or in the file's order. Integer
// formats are OpenImageIO's normalised values in [0, 1] (still
// sRGB-encoded: no colour conversion here). Throws ImageError.
Image ReadImage(const std::string& path);

// A luminance image ({"Y"}) from any format OpenImageIO reads:
//   a channel named "Y" is taken as is; else channels named R, G, B (or the
//   first three, if there are at least three) give
//   Y = 0.2126 R + 0.7152 G + 0.0722 B (Rec. 709); else the first channel
//   (grey, or grey + alpha). Alpha is ignored.
//   Integer formats (PNG, JPEG, 8/16-bit TIFF) are decoded to linear first:
//   with the sRGB curve, unless the file declares linear data or a plain
//   gamma (OpenImageIO's "oiio:ColorSpace" "Linear" / "GammaX"). Float
//   formats (EXR, HDR, float TIFF) are linear as stored.
// Throws ImageError for files that are not readable images, a size other
// than expected_width x expected_height (pass 0, 0 to accept any), and NaN,
// infinite or negative values in the channels used (naming the first such
// pixel as (x, y), x to the right and y down from the top-left).
Image ReadLuminanceImage(const std::string& path, int expected_width, int expected_height);

// How a target's integer values decode to linear: as the file declares
// (ReadLuminanceImage; an integer file that declares no colour space is an
// error then), or as the scene says.
enum class TargetColorSpace { kFromFile, kSrgb, kLinear };

// ReadLuminanceImage with the colour space given. Float formats are linear
// whatever is given.
Image ReadTargetImage(const std::string& path, int expected_width, int expected_height, TargetColorSpace space);

// A mask: nonzero in the first channel = the pixel counts. Throws ImageError
// for an unreadable file, another size, or a mask without any nonzero pixel.
std::vector<bool> ReadMask(const std::string& path, int expected_width, int expected_height);

// The sRGB transfer curve and its inverse, on [0, 1].
double SrgbEncode(double linear);
double SrgbDecode(double encoded);

}  // namespace hairceres
