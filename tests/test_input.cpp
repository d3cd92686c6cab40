// Hostile input to every parser and protocol peer: the sim-remote client against a fake server
// that answers with sizes beyond its datagram, `rig-sim` against a second client and truncated
// datagrams, the comedi backend's conversion and range checks (pure functions: no card here),
// duplicate YAML keys, and the strict number parser, bounded file reading and message escaping
// shared by the schedule, rig and material readers and --fault. Loopback UDP only.
#include <smactl/common/input.hpp>
#include <smactl/models/material.hpp>
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/comedi_convert.hpp>
#include <smactl/runtime/comedi_daq.hpp>
#include <smactl/runtime/fault_daq.hpp>
#include <smactl/runtime/remote.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/rig_server.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/schedule.hpp>

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <thread>

namespace {

namespace rt = smactl::runtime;
namespace md = smactl::models;
namespace tr = smactl::trajectories;
namespace in = smactl::input;
namespace fs = std::filesystem;

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string example(const std::string& rel) {
  return read_text(std::string(SMACTL_SOURCE_DIR) + "/examples/" + rel);
}

/// A fresh directory under the test's temporary directory.
fs::path scratch(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("smactl-input-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string what_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

// ---------------------------------------------------------------------------------------------
// The strict number parser, escaping, bounded files

TEST(StrictInput, NumbersTakeTheWholeTextOrNothing) {
  EXPECT_DOUBLE_EQ(in::parse_number("20").value, 20);
  EXPECT_DOUBLE_EQ(in::parse_number("+4.5e-3").value, 4.5e-3);
  EXPECT_DOUBLE_EQ(in::parse_number("-0.25").value, -0.25);
  EXPECT_EQ(in::parse_number("20abc").error, in::NumberError::not_a_number);
  EXPECT_EQ(in::parse_number(" 20").error, in::NumberError::not_a_number);
  EXPECT_EQ(in::parse_number("0x10").error, in::NumberError::not_a_number);
  EXPECT_EQ(in::parse_number("+-1").error, in::NumberError::not_a_number);
  EXPECT_EQ(in::parse_number("").error, in::NumberError::empty);
  EXPECT_EQ(in::parse_number("nan").error, in::NumberError::not_finite);
  EXPECT_EQ(in::parse_number("inf").error, in::NumberError::not_finite);
  EXPECT_EQ(in::parse_number(".nan").error, in::NumberError::not_finite);
  EXPECT_EQ(in::parse_number("-.inf").error, in::NumberError::not_finite);
  EXPECT_EQ(in::parse_number("1e-400").error, in::NumberError::underflow);
  EXPECT_EQ(in::parse_number("-1e400").error, in::NumberError::overflow);
  EXPECT_NE(in::number_problem("1e-400", in::NumberError::underflow).find("out of range"),
            std::string::npos);
  std::int64_t v = 0;
  EXPECT_TRUE(in::parse_integer("42", v, 0, 100));
  EXPECT_EQ(v, 42);
  EXPECT_FALSE(in::parse_integer("99999999999999999999", v, 0, INT64_MAX));
  EXPECT_FALSE(in::parse_integer("4x", v, 0, 100));
}

TEST(StrictInput, EscapesBinaryBytesAndNuls) {
  const std::string raw("a\0b\x01\xff\\", 6);
  EXPECT_EQ(in::escape(raw), "a\\x00b\\x01\\xff\\x5c");
  EXPECT_EQ(in::escape(std::string(200, 'x'), 10), "xxxxxxxxxx...");
}

TEST(StrictInput, SampleRateWithTrailingTextIsRefused) {
  const std::string text =
      "# format: smactl-schedule/1\n# sample_rate_Hz: 20abc\ntime_s,current_wire_A\n0,0\n0.05,0\n";
  const std::string e = what_of([&] { tr::parse_schedule(text, "s.csv"); });
  EXPECT_NE(e.find("s.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("'20abc' is not a number"), std::string::npos) << e;
}

TEST(StrictInput, UnderflowIsOutOfRangeNotNotANumber) {
  const std::string csv =
      "# format: smactl-schedule/1\n# sample_rate_Hz: 20\ntime_s,current_wire_A\n0,1e-400\n";
  const std::string e = what_of([&] { tr::parse_schedule(csv, "s.csv"); });
  EXPECT_NE(e.find("s.csv:4"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
  EXPECT_EQ(e.find("not a number"), std::string::npos) << e;
  std::string rig = example("rigs/mass.yaml");
  rig.replace(rig.find("ambient_C: 22"), 13, "ambient_C: 1e-400");
  const std::string r = what_of([&] { md::parse_rig(rig, "r.yaml"); });
  EXPECT_NE(r.find("r.yaml:9"), std::string::npos) << r;
  EXPECT_NE(r.find("out of range"), std::string::npos) << r;
  std::string rig2 = example("rigs/mass.yaml");
  rig2.replace(rig2.find("ambient_C: 22"), 13, "ambient_C: 22abc");
  EXPECT_NE(what_of([&] { md::parse_rig(rig2, "r.yaml"); }).find("'22abc' is not a number"),
            std::string::npos);
}

TEST(StrictInput, BinaryBytesInMessagesAreEscaped) {
  const std::string csv =
      std::string("# format: smactl-schedule/1\n# sample_rate_Hz: 20\ntime_s,current_w_A,x\x01") +
      std::string(1, '\0') + "\xfey\n0,0,0\n";
  const std::string e = what_of([&] { tr::parse_schedule(csv, "s.csv"); });
  EXPECT_NE(e.find("'x\\x01\\x00\\xfey'"), std::string::npos) << e;
  for (const char c : e)
    EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "raw byte " << int(static_cast<unsigned char>(c));
  std::string rig = example("rigs/mass.yaml");
  rig.replace(rig.find("type: mass"), 10, "type: \"m\\x01\\0\"");
  const std::string r = what_of([&] { md::parse_rig(rig, "r.yaml"); });
  EXPECT_NE(r.find("m\\x01\\x00"), std::string::npos) << r;
}

TEST(StrictInput, NonRegularAndOversizedFilesAreRefused) {
  for (const char* dev : {"/dev/zero", "/dev/urandom"}) {
    const std::string r = what_of([&] { md::load_rig_file(dev); });
    EXPECT_NE(r.find("not a regular file"), std::string::npos) << r;
    const std::string s = what_of([&] { tr::read_schedule_file(dev); });
    EXPECT_NE(s.find("not a regular file"), std::string::npos) << s;
    const std::string m = what_of([&] { md::load_material_file(dev); });
    EXPECT_NE(m.find("not a regular file"), std::string::npos) << m;
  }
  const fs::path d = scratch("files");
  const std::string fifo = (d / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(what_of([&] { tr::read_schedule_file(fifo); }).find("not a regular file"),
            std::string::npos);
  // material: in a rig file, pointing at a device
  std::string rig = example("rigs/mass.yaml");
  rig.replace(rig.find("material: niti-default"), 22, "material: /dev/zero");
  const std::string rm = what_of([&] { md::parse_rig(rig, "r.yaml"); });
  EXPECT_NE(rm.find("r.yaml:8"), std::string::npos) << rm;
  EXPECT_NE(rm.find("not a regular file"), std::string::npos) << rm;
  // above the size limit (a sparse file: nothing is written)
  const std::string big = (d / "big.yaml").string();
  { std::ofstream(big) << "format: smactl-rig/1\n"; }
  fs::resize_file(big, in::kMaxYamlBytes + 1);
  const std::string b = what_of([&] { md::load_rig_file(big); });
  EXPECT_NE(b.find("above the limit"), std::string::npos) << b;
  const std::string bigcsv = (d / "big.csv").string();
  { std::ofstream(bigcsv) << "# format: smactl-schedule/1\n"; }
  fs::resize_file(bigcsv, in::kMaxCsvBytes + 1);
  EXPECT_NE(what_of([&] { tr::read_schedule_file(bigcsv); }).find("above the limit"),
            std::string::npos);
  fs::remove_all(d);
}

TEST(StrictInput, OneChannelRigRefusesAnotherChannelsColumn) {
  const md::Rig rig = md::resolve_rig("mass");
  const md::VirtualRig vr(rig);
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  const std::string csv =
      "# format: smactl-schedule/1\n# sample_rate_Hz: 20\ntime_s,current_pair_A\n0,0\n0.05,0\n";
  const std::string e = what_of([&] { rt::schedule_data(tr::parse_schedule(csv, "s.csv"), cfg); });
  EXPECT_NE(e.find("no column current_wire_A"), std::string::npos) << e;
  const std::string ok =
      "# format: smactl-schedule/1\n# sample_rate_Hz: 20\ntime_s,current_wire_A\n0,0\n0.05,0\n";
  EXPECT_EQ(rt::schedule_data(tr::parse_schedule(ok, "s.csv"), cfg).current_A.size(), 1u);
}

TEST(StrictInput, FaultSpecsAreBounded) {
  EXPECT_EQ(rt::parse_fault("stall@20:0.3").tick, 20);
  EXPECT_EQ(rt::parse_fault("read-error@5x3").ticks, 3);
  for (const char* bad : {"read-error@99999999999999999999", "read-error@1x99999999999999999999",
                          "read-error@9223372036854775807x9223372036854775807", "stall@1:nan",
                          "stall@1:-1", "stall@1:1e300", "jump@1:inf", "jump@1:1e-400",
                          "stall@1:0.3abc", "read-error@-1", "read-error@1x0", "read-error@"}) {
    EXPECT_THROW(rt::parse_fault(bad), std::invalid_argument) << bad;
  }
}

// ---------------------------------------------------------------------------------------------
// Duplicate YAML keys

TEST(YamlDuplicates, RigFileKeyGivenTwiceIsRefusedNamingFileLineKey) {
  std::string rig = example("rigs/mass.yaml");
  const auto at = rig.find("  max_temperature_C: 100");
  rig.insert(at, "  max_current_A: 0.3\n");  // after max_current_A: 1.0, which would win
  const std::string e = what_of([&] { md::parse_rig(rig, "dup.yaml"); });
  EXPECT_NE(e.find("dup.yaml:22:"), std::string::npos) << e;
  EXPECT_NE(e.find("duplicate key 'max_current_A'"), std::string::npos) << e;
  EXPECT_NE(e.find("first at line 21"), std::string::npos) << e;
  std::string top = example("rigs/mass.yaml") + "sample_rate_Hz: 50\n";
  EXPECT_NE(what_of([&] { md::parse_rig(top, "dup.yaml"); }).find("duplicate key 'sample_rate_Hz'"),
            std::string::npos);
  std::string flow = example("rigs/mass.yaml");
  flow.replace(flow.find("{resolution_mm: 0.006,"), 22, "{resolution_mm: 0.006, resolution_mm: 1,");
  EXPECT_NE(what_of([&] { md::parse_rig(flow, "dup.yaml"); }).find("duplicate key 'resolution_mm'"),
            std::string::npos);
}

TEST(YamlDuplicates, MaterialFileKeyGivenTwiceIsRefused) {
  std::string mat = example("materials/niti-synthetic.yaml") + "name: other\n";
  const std::string e = what_of([&] { md::parse_material(mat, "m.yaml"); });
  EXPECT_NE(e.find("m.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("duplicate key 'name'"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------------
// The sim-remote client against a fake server

/// A UDP server on 127.0.0.1 that answers each datagram with what `answer` returns (raw bytes).
class FakeServer {
 public:
  using Answer = std::function<std::string(const rt::remote::Message& request)>;
  explicit FakeServer(Answer a) : answer_(std::move(a)) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    socklen_t len = sizeof addr;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeServer() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  int port() const { return port_; }

 private:
  void serve() {
    auto msg = std::make_unique<rt::remote::Message>();
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      sockaddr_in from{};
      socklen_t flen = sizeof from;
      const ssize_t n =
          ::recvfrom(fd_, msg.get(), sizeof *msg, 0, reinterpret_cast<sockaddr*>(&from), &flen);
      if (n < static_cast<ssize_t>(rt::remote::kHeaderSize)) continue;
      const std::string out = answer_(*msg);
      if (!out.empty())
        ::sendto(fd_, out.data(), out.size(), 0, reinterpret_cast<sockaddr*>(&from), flen);
    }
  }
  Answer answer_;
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

std::string bytes(const rt::remote::Message& m, std::size_t n) {
  return std::string(reinterpret_cast<const char*>(&m), n);
}

/// A well-formed hello reply for the mass rig (1 output, 1 channel, no diagnostics, 20 Hz).
rt::remote::Message hello_reply(const rt::remote::Message& req) {
  rt::remote::Message r;
  r.seq = req.seq;
  r.op = req.op;
  r.count = 4;
  r.values[0] = 1;
  r.values[1] = 1;
  r.values[2] = 0;
  r.values[3] = 20;
  const std::string text = "rig=mass\ndiagnostics=\n";
  std::memcpy(r.text, text.data(), text.size());
  r.text_size = static_cast<std::uint16_t>(text.size());
  return r;
}

TEST(RemoteClient, HelloReplyWithTextSizeBeyondItsMaximumIsRefused) {
  // text_size 65535 in a datagram that holds the whole message: the old client read 61 kB past it
  FakeServer server([](const rt::remote::Message& req) {
    rt::remote::Message r = hello_reply(req);
    r.text_size = 65535;
    return bytes(r, sizeof r);
  });
  auto daq = std::make_unique<rt::RemoteDaq>("127.0.0.1", server.port(), 0.5);
  EXPECT_EQ(daq->open(), rt::DaqStatus::no_device);
  const std::string m = daq->error_message();
  EXPECT_NE(m.find("malformed reply"), std::string::npos) << m;
  EXPECT_NE(m.find("text_size 65535"), std::string::npos) << m;
}

TEST(RemoteClient, HelloReplyShorterThanItsTextSizeIsRefused) {
  FakeServer server([](const rt::remote::Message& req) {
    const rt::remote::Message r = hello_reply(req);
    return bytes(r, rt::remote::kHeaderSize + 4 * sizeof(double));  // the text is not in it
  });
  auto daq = std::make_unique<rt::RemoteDaq>("127.0.0.1", server.port(), 0.5);
  EXPECT_EQ(daq->open(), rt::DaqStatus::no_device);
  EXPECT_NE(std::string(daq->error_message()).find("shorter than its count or text_size"),
            std::string::npos)
      << daq->error_message();
}

TEST(RemoteClient, HelloReplyWithNonsenseCountsIsRefused) {
  FakeServer server([](const rt::remote::Message& req) {
    rt::remote::Message r = hello_reply(req);
    r.values[0] = std::nan("");
    r.values[1] = 1e300;
    return bytes(r, rt::remote::wire_size(r));
  });
  auto daq = std::make_unique<rt::RemoteDaq>("127.0.0.1", server.port(), 0.5);
  EXPECT_EQ(daq->open(), rt::DaqStatus::no_device);
  EXPECT_NE(std::string(daq->error_message()).find("malformed hello reply"), std::string::npos)
      << daq->error_message();
}

TEST(RemoteClient, ReadAndWriteRepliesAreCheckedAgainstTheirLength) {
  std::atomic<int> mode{0};
  FakeServer server([&](const rt::remote::Message& req) {
    const auto op = static_cast<rt::remote::Op>(req.op);
    if (op == rt::remote::Op::hello) {
      const rt::remote::Message r = hello_reply(req);
      return bytes(r, rt::remote::wire_size(r));
    }
    rt::remote::Message r;
    r.seq = req.seq;
    r.op = req.op;
    if (op == rt::remote::Op::read || op == rt::remote::Op::write) {
      r.count = mode == 0 ? 1 : (mode == 1 ? 60000 : 0);
      r.values[0] = 0.001;
      // mode 0: header only although count says 1 value; 1: count beyond the maximum; 2: no values
      return bytes(r, rt::remote::kHeaderSize);
    }
    return bytes(r, rt::remote::kHeaderSize);
  });
  const md::VirtualRig vr(md::resolve_rig("mass"));
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  auto daq = std::make_unique<rt::RemoteDaq>("127.0.0.1", server.port(), 0.5);
  ASSERT_EQ(daq->open(), rt::DaqStatus::ok) << daq->error_message();
  ASSERT_EQ(daq->configure(cfg), rt::DaqStatus::ok) << daq->error_message();
  ASSERT_EQ(daq->start(), rt::DaqStatus::ok) << daq->error_message();
  double y[1] = {0}, cur[1] = {0.1}, written[1] = {-7};
  for (int m = 0; m < 3; ++m) {
    mode = m;
    EXPECT_NE(daq->read(y), rt::DaqStatus::ok) << "mode " << m;
    EXPECT_NE(daq->write(cur, written), rt::DaqStatus::ok) << "mode " << m;
    EXPECT_EQ(written[0], -7) << "mode " << m << ": a stale value was taken as written";
  }
}

// ---------------------------------------------------------------------------------------------
// rig-sim: session ownership, truncated datagrams, loopback only

/// serve_rig on 127.0.0.1 in a thread; stops after `once` bye or idle.
struct Server {
  explicit Server(const md::Rig& rig, double session_timeout_s = 2.0) {
    rt::RigServerOptions o;
    o.port = 0;
    o.once = true;
    o.idle_exit_s = 3;
    o.watchdog_s = 5;
    o.session_timeout_s = session_timeout_s;
    thread = std::thread([this, rig, o] {
      stats = rt::serve_rig(
          rig, o, [this](int p) { port = p; }, log);
    });
    for (int i = 0; i < 500 && port == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ~Server() { join(); }
  void join() {
    if (thread.joinable()) thread.join();
  }
  std::atomic<int> port{0};
  std::ostringstream log;
  rt::RigServerStats stats;
  std::thread thread;
};

/// A raw protocol client on its own socket (its own port: another client to the server).
struct RawClient {
  explicit RawClient(int port) {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  ~RawClient() { ::close(fd); }
  /// Sends the first `n` bytes of m (default: its wire size), returns the reply (status 255: none).
  rt::remote::Message call(rt::remote::Message m, std::size_t n = 0) {
    m.seq = ++seq;
    ::send(fd, &m, n ? n : rt::remote::wire_size(m), 0);
    rt::remote::Message r;
    r.status = 255;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 1000) > 0) {
      const ssize_t got = ::recv(fd, &r, sizeof r, 0);
      if (got < static_cast<ssize_t>(rt::remote::kHeaderSize)) r.status = 255;
    }
    return r;
  }
  int fd = -1;
  std::uint32_t seq = 100;
};

rt::remote::Message op(rt::remote::Op o, std::uint16_t count = 0) {
  rt::remote::Message m;
  m.op = static_cast<std::uint16_t>(o);
  m.count = count;
  return m;
}

TEST(RigSim, SecondClientsHelloIsRefusedAndTheSessionRunsOn) {
  const md::Rig rig = md::resolve_rig("mass");
  const md::VirtualRig vr(rig);
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  Server server(rig);
  ASSERT_GT(server.port, 0);
  {
    auto a = std::make_unique<rt::RemoteDaq>("127.0.0.1", server.port, 1.0);
    ASSERT_EQ(a->open(), rt::DaqStatus::ok) << a->error_message();
    ASSERT_EQ(a->configure(cfg), rt::DaqStatus::ok) << a->error_message();
    ASSERT_EQ(a->start(), rt::DaqStatus::ok) << a->error_message();
    double y[1], cur[1] = {0.3}, w[1];
    ASSERT_EQ(a->write(cur, w), rt::DaqStatus::ok);
    RawClient b(server.port);
    const rt::remote::Message r = b.call(op(rt::remote::Op::hello));
    EXPECT_EQ(r.status, static_cast<std::uint16_t>(rt::DaqStatus::wrong_state));
    EXPECT_NE(
        std::string(r.text, std::min<std::size_t>(r.text_size, rt::remote::kMaxText)).find("busy"),
        std::string::npos);
    // nor can it write into, zero or stop the session
    rt::remote::Message wm = op(rt::remote::Op::write, 1);
    wm.values[0] = 1.0;
    EXPECT_NE(b.call(wm).status, static_cast<std::uint16_t>(rt::DaqStatus::ok));
    EXPECT_NE(b.call(op(rt::remote::Op::zero)).status,
              static_cast<std::uint16_t>(rt::DaqStatus::ok));
    EXPECT_EQ(b.call(op(rt::remote::Op::bye)).status, 255);  // no reply, and the session goes on
    EXPECT_EQ(a->read(y), rt::DaqStatus::ok) << a->error_message();
    EXPECT_EQ(a->write(cur, w), rt::DaqStatus::ok) << a->error_message();
    EXPECT_NEAR(w[0], 0.3, 1e-3);
    a->close();
  }
  server.join();
  EXPECT_EQ(server.stats.sessions, 1);
  EXPECT_GE(server.stats.refused, 4);
  EXPECT_EQ(server.stats.writes, 2);
}

TEST(RigSim, SilentOwnersSessionMayBeReplaced) {
  const md::Rig rig = md::resolve_rig("mass");
  Server server(rig, 0.2);
  ASSERT_GT(server.port, 0);
  RawClient a(server.port), b(server.port);
  ASSERT_EQ(a.call(op(rt::remote::Op::hello)).status, 0);
  ASSERT_EQ(b.call(op(rt::remote::Op::hello)).status,
            static_cast<std::uint16_t>(rt::DaqStatus::wrong_state));
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_EQ(b.call(op(rt::remote::Op::hello)).status, 0);  // a went silent: b's session now
  b.call(op(rt::remote::Op::bye));
}

TEST(RigSim, DatagramShorterThanItsCountIsNotApplied) {
  const md::Rig rig = md::resolve_rig("mass");
  Server server(rig);
  ASSERT_GT(server.port, 0);
  RawClient a(server.port);
  ASSERT_EQ(a.call(op(rt::remote::Op::hello)).status, 0);
  ASSERT_EQ(a.call(op(rt::remote::Op::start)).status, 0);
  rt::remote::Message w = op(rt::remote::Op::write, 1);
  w.values[0] = 0.4;
  const rt::remote::Message ok = a.call(w);
  ASSERT_EQ(ok.status, 0);
  // the same write cut after its header: the 0.4 A still in the server's buffer must not be used
  const rt::remote::Message cut = a.call(w, rt::remote::kHeaderSize);
  EXPECT_EQ(cut.status, static_cast<std::uint16_t>(rt::DaqStatus::write_error));
  EXPECT_NE(std::string(cut.text, std::min<std::size_t>(cut.text_size, rt::remote::kMaxText))
                .find("malformed"),
            std::string::npos);
  rt::remote::Message huge = op(rt::remote::Op::write, 60000);
  EXPECT_EQ(a.call(huge, sizeof huge).status,
            static_cast<std::uint16_t>(rt::DaqStatus::write_error));
  a.call(op(rt::remote::Op::bye));
  server.join();
  EXPECT_EQ(server.stats.writes, 1);
  EXPECT_EQ(server.stats.malformed, 2);
}

TEST(RigSim, NonLoopbackBindIsRefusedWithoutTheFlag) {
  rt::RigServerOptions o;
  o.bind_address = "0.0.0.0";
  o.port = 0;
  std::ostringstream log;
  const std::string e = what_of([&] { rt::serve_rig(md::resolve_rig("mass"), o, {}, log); });
  EXPECT_NE(e.find("not a loopback address"), std::string::npos) << e;
  EXPECT_NE(e.find("--allow-non-loopback"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------------
// comedi: the conversion and the open-time range check (no card on this machine)

TEST(Comedi, RawValueIsClampedToTheConverter) {
  namespace cc = rt::comedi_convert;
  // +-5 V, 16 bit: raw = (v + 5) * 65535 / 10 (a linear from-physical polynomial)
  cc::Polynomial bipolar;
  bipolar.coefficients[0] = 32767.5;
  bipolar.coefficients[1] = 6553.5;
  EXPECT_EQ(cc::raw_from_volts(10, bipolar, 65535, 32768), 65535u);  // comedi_from_physical: 98302
  EXPECT_EQ(cc::raw_from_volts(-10, bipolar, 65535, 32768), 0u);
  EXPECT_EQ(cc::raw_from_volts(0, bipolar, 65535, 32768), 32768u);
  EXPECT_EQ(cc::raw_from_volts(std::nan(""), bipolar, 65535, 32768), 32768u);
  // 0..5 V: -1 V wrapped to 4294960742 in comedi_from_physical
  cc::Polynomial unipolar;
  unipolar.coefficients[0] = 0;
  unipolar.coefficients[1] = 13107;
  EXPECT_EQ(cc::raw_from_volts(-1, unipolar, 65535, 0), 0u);
  EXPECT_EQ(cc::raw_from_volts(1e300, unipolar, 65535, 0), 65535u);
}

TEST(Comedi, CurrentRangeAndZeroMustFitTheOutputRange) {
  namespace cc = rt::comedi_convert;
  rt::DaqChannelMap m;
  m.per_volt = 0.1;  // 1 A needs 10 V
  std::string e = cc::check_output_range("output 'wire'", 2, -5, 5, m, 1.0, false);
  EXPECT_NE(e.find("output 'wire'"), std::string::npos) << e;
  EXPECT_NE(e.find("range 2"), std::string::npos) << e;
  EXPECT_NE(e.find("1 A"), std::string::npos) << e;
  EXPECT_NE(e.find("10 V"), std::string::npos) << e;
  EXPECT_NE(e.find("[-5, 5] V"), std::string::npos) << e;
  m.per_volt = 0.2;
  EXPECT_EQ(cc::check_output_range("output 'wire'", 0, -5, 5, m, 1.0, false), "");
  EXPECT_EQ(cc::check_output_range("output 'wire'", 0, 0, 5, m, 1.0, false), "");
  EXPECT_NE(cc::check_output_range("output 'pair'", 0, 0, 5, m, 1.0, true).find("lowest current"),
            std::string::npos);
  m.offset = -0.2;  // zero current needs +1 V: outside 2..5 V
  e = cc::check_output_range("output 'wire'", 1, 2, 5, m, 0.5, false);
  EXPECT_NE(e.find("zero current"), std::string::npos) << e;
  m.per_volt = 0;
  EXPECT_NE(cc::check_output_range("output 'wire'", 0, -5, 5, m, 1.0, false).find("per_volt"),
            std::string::npos);
}

TEST(Comedi, WithoutADeviceOpenFailsCleanly) {
  rt::ComediDaq daq("/dev/comedi-not-here");
  EXPECT_EQ(daq.open(), rt::DaqStatus::no_device);
  EXPECT_NE(std::string(daq.error_message()).find("/dev/comedi-not-here"), std::string::npos);
  EXPECT_FALSE(daq.signal_safe_zero()) << "nothing configured: no zero could have been sent";
  daq.close();
  EXPECT_FALSE(daq.signal_safe_zero());
}

}  // namespace
