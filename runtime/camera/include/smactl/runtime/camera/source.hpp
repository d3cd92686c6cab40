// Where frames come from: a directory of PGM/PNG files (replay and tests), a V4L2 camera
// (/dev/videoN, 8-bit grey or the Y of YUYV), or the renderer (a simulated camera). A source
// fills a caller-owned GreyImage of its size; DirectorySource with PGM files, V4L2Source and
// SyntheticSource do not allocate per frame, nor does PNG replay (PngDecoder's arena).
#pragma once

#include <smactl/runtime/camera/geometry.hpp>
#include <smactl/runtime/camera/image.hpp>
#include <smactl/runtime/camera/render.hpp>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace smactl::runtime::camera {

enum class SourceStatus { ok, end_of_stream, error };

class ImageSource {
 public:
  virtual ~ImageSource() = default;
  /// For messages: the directory or device.
  virtual const std::string& name() const = 0;
  virtual int width_px() const = 0;
  virtual int height_px() const = 0;
  /// The next frame into `out`, which must already be width_px() x height_px().
  virtual SourceStatus next(GreyImage& out) = 0;
  /// What went wrong in the last next() that returned error (empty otherwise).
  virtual const std::string& error() const = 0;
};

/// The *.pgm and *.png files of a directory in name order (frame_000000.pgm, ...). The
/// constructor lists and sizes them (reads the first), throws CameraError naming the
/// directory when it is missing, empty or its first file unreadable; a later file of another
/// size is an error of next().
class DirectorySource final : public ImageSource {
 public:
  explicit DirectorySource(const std::string& directory);
  const std::string& name() const override { return dir_; }
  int width_px() const override { return width_; }
  int height_px() const override { return height_; }
  SourceStatus next(GreyImage& out) override;
  const std::string& error() const override { return error_; }
  const std::vector<std::string>& files() const { return files_; }
  std::size_t position() const { return next_; }

 private:
  std::string dir_, error_;
  std::vector<std::string> files_;
  std::vector<std::uint8_t> buffer_;  // largest file
  std::unique_ptr<PngDecoder> png_;   // the first frame's width
  std::size_t next_ = 0;
  int width_ = 0, height_ = 0;
};

/// A V4L2 capture device, streaming through mmap buffers. The constructor throws CameraError
/// naming the device when it does not exist, is not a capture device, cannot stream, or offers
/// neither GREY nor YUYV at the requested size.
class V4L2Source final : public ImageSource {
 public:
  V4L2Source(const std::string& device, int width_px, int height_px, double timeout_s = 1.0);
  ~V4L2Source() override;
  V4L2Source(const V4L2Source&) = delete;
  V4L2Source& operator=(const V4L2Source&) = delete;
  const std::string& name() const override { return device_; }
  int width_px() const override { return width_; }
  int height_px() const override { return height_; }
  SourceStatus next(GreyImage& out) override;
  const std::string& error() const override { return error_; }

 private:
  std::string device_, error_;
  int fd_ = -1, width_ = 0, height_ = 0, bytes_per_line_ = 0, timeout_ms_ = 1000;
  bool yuyv_ = false, streaming_ = false;
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };
  std::vector<Buffer> buffers_;
};

/// A simulated camera: renders the frame with the curvatures last set (set them each tick
/// from the plant), stamped with the time given.
class SyntheticSource final : public ImageSource {
 public:
  SyntheticSource(const CameraGeometry& g, const RenderOptions& o);
  void set_shape(std::span<const double> curvature_per_m, double time_s);
  const std::string& name() const override { return name_; }
  int width_px() const override { return renderer_.geometry().width_px; }
  int height_px() const override { return renderer_.geometry().height_px; }
  SourceStatus next(GreyImage& out) override;
  const std::string& error() const override { return error_; }

 private:
  FrameRenderer renderer_;
  std::array<double, kBeams> psi_{};
  double time_s_ = 0;
  std::string name_ = "synthetic camera", error_;
};

/// "/dev/..." opens a V4L2Source of the geometry's size, anything else a DirectorySource.
std::unique_ptr<ImageSource> open_source(const std::string& spec, const CameraGeometry& g);

}  // namespace smactl::runtime::camera
