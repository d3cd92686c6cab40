#include <smactl/runtime/camera/geometry.hpp>
#include <smactl/runtime/camera/image.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#ifdef SMACTL_CAMERA_HAVE_PNG
#include <png.h>
#endif

namespace smactl::runtime::camera {

bool png_supported() {
#ifdef SMACTL_CAMERA_HAVE_PNG
  return true;
#else
  return false;
#endif
}

namespace {

/// A cursor over a PGM header: whitespace and '#' comments between fields (Netpbm rules).
struct PgmCursor {
  const std::uint8_t* p;
  const std::uint8_t* end;
  const std::string& source;
  GreyImage& out;

  void skip() {
    while (p < end) {
      if (*p == '#') {
        const std::uint8_t* line = p + 1;
        while (p < end && *p != '\n') ++p;
        comment(line, p);
      } else if (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') {
        ++p;
      } else {
        break;
      }
    }
  }
  // "# time_s: 1.25" carries the frame's time (written by write_pgm)
  void comment(const std::uint8_t* b, const std::uint8_t* e) {
    static constexpr char key[] = "time_s:";
    while (b < e && *b == ' ') ++b;
    const std::size_t n = sizeof(key) - 1;
    if (static_cast<std::size_t>(e - b) <= n || std::memcmp(b, key, n) != 0) return;
    char buf[64];
    const std::size_t len = std::min<std::size_t>(static_cast<std::size_t>(e - b) - n, sizeof(buf) - 1);
    std::memcpy(buf, b + n, len);
    buf[len] = 0;
    char* stop = nullptr;
    const double t = std::strtod(buf, &stop);
    if (stop != buf && std::isfinite(t)) out.time_s = t;
  }
  long integer(const char* field, long lo, long hi) {
    skip();
    long v = 0;
    int digits = 0;
    while (p < end && *p >= '0' && *p <= '9' && digits < 10) {
      v = v * 10 + (*p - '0');
      ++p;
      ++digits;
    }
    if (digits == 0) {
      throw CameraError(source + ": PGM header: expected the " + std::string(field) +
                        " (a number), found " + (p < end ? "'" + std::string(1, static_cast<char>(*p)) + "'" : "the end of the file"));
    }
    if (v < lo || v > hi) {
      throw CameraError(source + ": PGM header: " + field + " " + std::to_string(v) +
                        " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" +
                        (std::strcmp(field, "maxval") == 0 ? " (8-bit grey images only)" : ""));
    }
    return v;
  }
};

}  // namespace

void parse_pgm(const std::uint8_t* data, std::size_t size, const std::string& source,
               GreyImage& out) {
  if (size < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2')) {
    throw CameraError(source + ": not a PGM file (expected the magic 'P5' or 'P2')");
  }
  const bool binary = data[1] == '5';
  out.time_s = std::numeric_limits<double>::quiet_NaN();
  PgmCursor c{data + 2, data + size, source, out};
  const long w = c.integer("width", 1, 1 << 15), h = c.integer("height", 1, 1 << 15);
  const long maxval = c.integer("maxval", 1, 255);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (out.width != w || out.height != h || out.pixels.size() != n) {
    out.width = static_cast<int>(w);
    out.height = static_cast<int>(h);
    out.pixels.resize(n);
  }
  const auto scale = [maxval](long v) {
    return static_cast<std::uint8_t>(maxval == 255 ? v : (v * 255 + maxval / 2) / maxval);
  };
  if (binary) {
    if (c.p >= c.end) throw CameraError(source + ": PGM: no pixel data after the header");
    ++c.p;  // exactly one whitespace byte ends the header
    if (static_cast<std::size_t>(c.end - c.p) < n) {
      throw CameraError(source + ": PGM: truncated: " + std::to_string(w) + " x " +
                        std::to_string(h) + " needs " + std::to_string(n) + " pixel bytes, the file has " +
                        std::to_string(c.end - c.p));
    }
    if (maxval == 255) {
      std::memcpy(out.pixels.data(), c.p, n);
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        if (c.p[i] > maxval) {
          throw CameraError(source + ": PGM: pixel " + std::to_string(i) + " has value " +
                            std::to_string(c.p[i]) + " above maxval " + std::to_string(maxval));
        }
        out.pixels[i] = scale(c.p[i]);
      }
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const long v = c.integer("pixel value", 0, maxval);
      out.pixels[i] = scale(v);
    }
  }
}

namespace {

std::vector<std::uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CameraError(path + ": cannot open image file: " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

}  // namespace

bool png_size(const std::uint8_t* d, std::size_t n, int& width, int& height) {
  static constexpr std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n < 24 || std::memcmp(d, sig, 8) != 0 || std::memcmp(d + 12, "IHDR", 4) != 0) return false;
  const auto be32 = [](const std::uint8_t* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
  };
  const std::uint32_t w = be32(d + 16), h = be32(d + 20);
  if (w < 1 || h < 1 || w > (1u << 15) || h > (1u << 15)) return false;  // PGM's bounds
  width = static_cast<int>(w);
  height = static_cast<int>(h);
  return true;
}

#ifdef SMACTL_CAMERA_HAVE_PNG
namespace {

struct PngInput {
  const std::uint8_t* data;
  std::size_t size, pos;
};

png_voidp png_arena_malloc(png_structp png, png_alloc_size_t bytes) {
  return static_cast<PngDecoder*>(png_get_mem_ptr(png))->allocate(bytes);
}
void png_arena_free(png_structp, png_voidp) {}  // the arena is reset per image
void png_on_error(png_structp png, png_const_charp message) {
  static_cast<PngDecoder*>(png_get_error_ptr(png))->set_error(message);
  png_longjmp(png, 1);
}
void png_on_warning(png_structp, png_const_charp) {}
void png_read_memory(png_structp png, png_bytep out, png_size_t n) {
  auto* in = static_cast<PngInput*>(png_get_io_ptr(png));
  if (n > in->size - in->pos) png_error(png, "truncated");
  std::memcpy(out, in->data + in->pos, n);
  in->pos += n;
}

/// The decoding proper, after setjmp: nothing here needs cleaning up when libpng longjmps out.
bool png_run(png_structp png, png_infop info, GreyImage& out, PngDecoder& self) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_chunk_malloc_max(png, 64 * 1024);
  png_read_info(png, info);
  png_uint_32 w = 0, h = 0;
  int depth = 0, colour = 0;
  png_get_IHDR(png, info, &w, &h, &depth, &colour, nullptr, nullptr, nullptr);
  if (static_cast<int>(w) != out.width || static_cast<int>(h) != out.height) {
    self.set_error("the image's size differs from the expected one");
    return false;
  }
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (depth == 16) png_set_strip_16(png);
  if (colour & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
  if (colour == PNG_COLOR_TYPE_RGB || colour == PNG_COLOR_TYPE_RGB_ALPHA || colour == PNG_COLOR_TYPE_PALETTE) {
    png_set_rgb_to_gray_fixed(png, 1, -1, -1);
  }
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != w) {
    self.set_error("cannot convert the image to 8-bit grey");
    return false;
  }
  for (int pass = 0; pass < passes; ++pass) {
    for (png_uint_32 y = 0; y < h; ++y) png_read_row(png, out.pixels.data() + static_cast<std::size_t>(y) * w, nullptr);
  }
  return true;
}

}  // namespace
#endif

// zlib's inflate state and 32 kB window, libpng's structures, and a few row buffers of up to
// 8 bytes a pixel (16-bit RGBA before the transforms)
PngDecoder::PngDecoder(int max_width_px)
    : arena_(256 * 1024 + 6 * (static_cast<std::size_t>(max_width_px > 0 ? max_width_px : 1) * 8 + 64)) {}

PngDecoder::~PngDecoder() = default;

void* PngDecoder::allocate(std::size_t bytes) {
  const std::size_t at = (used_ + 15) & ~std::size_t{15};
  if (bytes > arena_.size() || at > arena_.size() - bytes) return nullptr;  // libpng: "out of memory"
  used_ = at + bytes;
  return arena_.data() + at;
}

void PngDecoder::set_error(const char* message) { std::snprintf(error_, sizeof error_, "PNG: %s", message); }

bool PngDecoder::decode(const std::uint8_t* data, std::size_t size, GreyImage& out) {
  error_[0] = 0;
  used_ = 0;
#ifdef SMACTL_CAMERA_HAVE_PNG
  if (out.pixels.size() != static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height)) {
    set_error("the output image has no pixels of its size");
    return false;
  }
  png_structp png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, this, png_on_error, png_on_warning, this,
                                             png_arena_malloc, png_arena_free);
  if (!png) {
    set_error("cannot create the decoder");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  PngInput in{data, size, 0};
  png_set_read_fn(png, &in, png_read_memory);
  const bool ok = info && png_run(png, info, out, *this);
  png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
  if (!ok && !error_[0]) set_error("cannot decode");
  out.time_s = std::numeric_limits<double>::quiet_NaN();
  return ok;
#else
  (void)data;
  (void)size;
  (void)out;
  set_error("PNG files are not supported by this build (libpng was not found); convert to PGM");
  return false;
#endif
}

GreyImage read_image(const std::string& path) {
  const std::vector<std::uint8_t> bytes = slurp(path);
  GreyImage img;
  static constexpr std::uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), png_sig, 8) == 0) {
#ifdef SMACTL_CAMERA_HAVE_PNG
    int w = 0, h = 0;
    if (!png_size(bytes.data(), bytes.size(), w, h)) throw CameraError(path + ": PNG: no valid IHDR chunk");
    img = GreyImage(w, h);
    PngDecoder decoder(w);
    if (!decoder.decode(bytes.data(), bytes.size(), img)) throw CameraError(path + ": " + decoder.error());
    return img;
#else
    throw CameraError(path + ": PNG files are not supported by this build (libpng was not found); "
                      "convert to PGM");
#endif
  }
  parse_pgm(bytes.data(), bytes.size(), path, img);
  return img;
}

void write_pgm(const std::string& path, const GreyImage& img) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw CameraError(path + ": cannot write image file: " + std::strerror(errno));
  out << "P5\n";
  if (std::isfinite(img.time_s)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "# time_s: %.17g\n", img.time_s);
    out << buf;
  }
  out << img.width << " " << img.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(img.pixels.data()),
            static_cast<std::streamsize>(img.pixels.size()));
  if (!out) throw CameraError(path + ": write failed");
}

void write_png(const std::string& path, const GreyImage& img) {
#ifdef SMACTL_CAMERA_HAVE_PNG
  png_image pi;
  std::memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  pi.width = static_cast<png_uint_32>(img.width);
  pi.height = static_cast<png_uint_32>(img.height);
  pi.format = PNG_FORMAT_GRAY;
  if (!png_image_write_to_file(&pi, path.c_str(), 0, img.pixels.data(), 0, nullptr)) {
    throw CameraError(path + ": PNG: " + pi.message);
  }
#else
  throw CameraError(path + ": PNG files are not supported by this build (libpng was not found)");
#endif
}

}  // namespace smactl::runtime::camera
