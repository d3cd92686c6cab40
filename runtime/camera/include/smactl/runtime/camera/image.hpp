// 8-bit grey images and their files: PGM (binary P5 and ASCII P2, maxval <= 255) written and
// read here, PNG through libpng when the build found it (SMACTL_CAMERA_HAVE_PNG). Grey 0 is
// black, 255 white (the thesis's frame grabber counted the other way round: its 0..128 marker
// range is 127..255 here). A frame's time travels in a PGM comment "# time_s: 1.25".
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace smactl::runtime::camera {

struct GreyImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  ///< row-major, width * height
  double time_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN when the file has none

  GreyImage() = default;
  GreyImage(int w, int h, std::uint8_t fill = 0)
      : width(w), height(h), pixels(static_cast<std::size_t>(w) * h, fill) {}
  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
  std::uint8_t& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

/// Whether this build reads and writes PNG.
bool png_supported();

/// Parses a PGM held in memory into `out`. If `out` already has the file's size its buffer is
/// reused (no allocation); otherwise it is resized. Throws CameraError "SOURCE: ..." naming
/// what is wrong (magic, header field, maxval, truncated data).
void parse_pgm(const std::uint8_t* data, std::size_t size, const std::string& source, GreyImage& out);

/// Decodes PNG files held in memory into a GreyImage of their size without touching the heap:
/// libpng's allocations (its structures, zlib's window, row buffers) come from an arena made
/// once by the constructor for images up to max_width_px wide, reset before every image.
/// Any PNG colour type and bit depth is converted to 8-bit grey (palette expanded, alpha
/// dropped, 16 bits stripped, RGB weighted by libpng's default coefficients). Ancillary chunk
/// data above 64 kB is refused. For the real-time loop's replay (DirectorySource).
class PngDecoder {
 public:
  explicit PngDecoder(int max_width_px);
  ~PngDecoder();
  PngDecoder(const PngDecoder&) = delete;
  PngDecoder& operator=(const PngDecoder&) = delete;
  /// Into `out`, which must already have the file's width and height (else an error). false
  /// with error() set when the data is not a readable PNG of that size or the arena ran out.
  bool decode(const std::uint8_t* data, std::size_t size, GreyImage& out);
  const char* error() const { return error_; }

  // for libpng's callbacks
  void* allocate(std::size_t bytes);
  void set_error(const char* message);

 private:
  std::vector<unsigned char> arena_;
  std::size_t used_ = 0;
  char error_[256] = {};
};

/// Width and height from a PNG's IHDR (false when the data does not start like a PNG).
bool png_size(const std::uint8_t* data, std::size_t size, int& width, int& height);

/// Reads a .pgm or .png file (by its contents: P5/P2 or the PNG signature).
GreyImage read_image(const std::string& path);
/// Writes binary PGM (P5) with a time_s comment when the image has one.
void write_pgm(const std::string& path, const GreyImage& img);
/// Writes an 8-bit grey PNG (throws CameraError when PNG is not supported by this build).
void write_png(const std::string& path, const GreyImage& img);

}  // namespace smactl::runtime::camera
