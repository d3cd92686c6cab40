// V4L2 capture (linux/videodev2.h): single-planar capture, mmap streaming I/O, GREY or YUYV.
// Not exercised against a device here (none on the build machines): the tests cover the
// failure when the device is absent.
#include <smactl/runtime/camera/source.hpp>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace smactl::runtime::camera {

namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

}  // namespace

V4L2Source::V4L2Source(const std::string& device, int width_px, int height_px, double timeout_s)
    : device_(device), width_(width_px), height_(height_px),
      timeout_ms_(static_cast<int>(timeout_s * 1000)) {
  const auto fail = [&](const std::string& what) {
    const std::string msg = device_ + ": " + what;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw CameraError(msg);
  };
  fd_ = ::open(device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    const int err = errno;
    fail(std::string("cannot open the camera: ") + std::strerror(err) +
         (err == ENOENT ? " (no V4L2 device there: is the camera connected? `ls /dev/video*`)" : ""));
  }
  v4l2_capability cap{};
  if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) fail("not a V4L2 device (VIDIOC_QUERYCAP failed)");
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) fail("is not a video capture device");
  if (!(caps & V4L2_CAP_STREAMING)) fail("does not support streaming I/O");
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<std::uint32_t>(width_px);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(height_px);
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  fmt.fmt.pix.pixelformat = V4L2_PIX_FMT_GREY;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0 || fmt.fmt.pix.pixelformat != V4L2_PIX_FMT_GREY) {
    fmt.fmt.pix.pixelformat = V4L2_PIX_FMT_YUYV;
    if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0 || fmt.fmt.pix.pixelformat != V4L2_PIX_FMT_YUYV) {
      fail("offers neither GREY nor YUYV pixels");
    }
    yuyv_ = true;
  }
  if (static_cast<int>(fmt.fmt.pix.width) != width_px || static_cast<int>(fmt.fmt.pix.height) != height_px) {
    fail("cannot deliver " + std::to_string(width_px) + " x " + std::to_string(height_px) +
         " (the driver offers " + std::to_string(fmt.fmt.pix.width) + " x " +
         std::to_string(fmt.fmt.pix.height) + "; set image_width_px/height_px in the rig file)");
  }
  bytes_per_line_ = static_cast<int>(fmt.fmt.pix.bytesperline);
  if (bytes_per_line_ == 0) bytes_per_line_ = width_px * (yuyv_ ? 2 : 1);
  v4l2_requestbuffers req{};
  req.count = 4;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0 || req.count < 2) fail("cannot allocate mmap buffers");
  buffers_.resize(req.count);
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) fail("VIDIOC_QUERYBUF failed");
    buffers_[i].length = b.length;
    buffers_[i].start = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (buffers_[i].start == MAP_FAILED) {
      buffers_[i].start = nullptr;
      fail("mmap of a capture buffer failed");
    }
    if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) fail("VIDIOC_QBUF failed");
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) fail("VIDIOC_STREAMON failed");
  streaming_ = true;
}

V4L2Source::~V4L2Source() {
  if (fd_ < 0) return;
  if (streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
  }
  for (const Buffer& b : buffers_) {
    if (b.start) ::munmap(b.start, b.length);
  }
  ::close(fd_);
}

SourceStatus V4L2Source::next(GreyImage& out) {
  if (out.width != width_ || out.height != height_ ||
      out.pixels.size() != static_cast<std::size_t>(width_) * height_) {
    error_ = device_ + ": next() needs an image of the source's size";
    return SourceStatus::error;
  }
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms_);
  if (r <= 0) {
    error_ = device_ + (r == 0 ? ": no frame within the timeout" : ": poll failed");
    return SourceStatus::error;
  }
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
    error_ = device_ + ": VIDIOC_DQBUF failed: " + std::strerror(errno);
    return SourceStatus::error;
  }
  const auto* src = static_cast<const std::uint8_t*>(buffers_[b.index].start);
  for (int y = 0; y < height_; ++y) {
    const std::uint8_t* row = src + static_cast<std::size_t>(y) * bytes_per_line_;
    std::uint8_t* dst = out.pixels.data() + static_cast<std::size_t>(y) * width_;
    if (yuyv_) {
      for (int x = 0; x < width_; ++x) dst[x] = row[2 * x];  // Y of Y0 U Y1 V
    } else {
      std::memcpy(dst, row, static_cast<std::size_t>(width_));
    }
  }
  out.time_s = static_cast<double>(b.timestamp.tv_sec) + 1e-6 * static_cast<double>(b.timestamp.tv_usec);
  if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) {
    error_ = device_ + ": VIDIOC_QBUF failed: " + std::strerror(errno);
    return SourceStatus::error;
  }
  return SourceStatus::ok;
}

}  // namespace smactl::runtime::camera
