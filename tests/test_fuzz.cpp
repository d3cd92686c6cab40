// Seeded fuzzing of every parser and of the rig-sim protocol in both directions, bounded in time
// so that it runs on every test run, also under ASan+UBSan (the sanitized pass of the test
// command). Each target mutates a corpus made from examples/ (rigs, materials, logs, current
// traces) and from schedules and protocol messages written by the code itself: bit flips, byte
// insertions and deletions, truncations, duplicated ranges, lines spliced from other inputs,
// numbers replaced by huge, tiny, negative, NaN or overflowing ones, YAML and CSV syntax
// characters, NULs and binary bytes. The contract checked: a parser either accepts the input or
// throws its own error type (CsvError, ScheduleError, RigError, MaterialError) with a message
// of printable characters; nothing else escapes; no sanitizer report; the protocol peers never
// crash, and every reply rig-sim sends passes remote::check_received.
//
// Time: each target runs for SMACTL_FUZZ_SECONDS (default 2 s) or 20000 inputs, whichever comes
// first, so the six targets take about 12 s. SMACTL_FUZZ_SEED picks another seed (default 1,
// printed); a failing input is written to the temporary directory and its path printed.
#include <smactl/common/input.hpp>
#include <smactl/models/material.hpp>
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/remote.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/rig_server.hpp>
#include <smactl/runtime/schedule.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/schedule.hpp>

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <thread>

namespace {

namespace rt = smactl::runtime;
namespace md = smactl::models;
namespace tr = smactl::trajectories;
namespace fs = std::filesystem;

double fuzz_seconds() {
  const char* s = std::getenv("SMACTL_FUZZ_SECONDS");
  const smactl::input::Number n = smactl::input::parse_number(s ? s : "");
  return n && n.value > 0 ? n.value : 2.0;
}

std::uint64_t fuzz_seed() {
  const char* s = std::getenv("SMACTL_FUZZ_SEED");
  std::int64_t v = 1;
  if (s) smactl::input::parse_integer(s, v, 0, INT64_MAX);
  return static_cast<std::uint64_t>(v);
}

constexpr long kMaxInputs = 20000;

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> files(const std::string& dir, const std::string& ext) {
  std::vector<std::string> out;
  for (const auto& e :
       fs::recursive_directory_iterator(std::string(SMACTL_SOURCE_DIR) + "/examples/" + dir)) {
    if (e.is_regular_file() && e.path().extension() == ext) out.push_back(read_text(e.path()));
  }
  std::sort(out.begin(), out.end());  // the same corpus order whatever the directory order
  return out;
}

/// The mutator: one to four random edits of a corpus entry.
class Mutator {
 public:
  Mutator(std::uint64_t seed, std::vector<std::string> corpus)
      : rng_(seed), corpus_(std::move(corpus)) {}

  std::string next() {
    std::string s = pick();
    const int edits = 1 + static_cast<int>(below(4));
    for (int i = 0; i < edits; ++i) edit(s);
    if (s.size() > 200000) s.resize(200000);
    return s;
  }
  std::size_t below(std::size_t n) {
    return n ? std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_) : 0;
  }
  std::mt19937_64& rng() { return rng_; }

 private:
  const std::string& pick() { return corpus_[below(corpus_.size())]; }

  void edit(std::string& s) {
    static const char* numbers[] = {"1e308", "-1e308", "1e400", "1e-400", "nan",
                                    "-inf",  ".inf",   "0",     "-0",     "99999999999999999999",
                                    "-1",    "1e-320", "0x10",  "1_000",  "20abc",
                                    "+",     ""};
    static const char* tokens[] = {":",      ": ", "\n", "{",           "}",    "[",
                                   "]",      ",",  "#",  "- ",          "&a ",  "*a",
                                   "!!str ", "'",  "\"", "\t",          "\r\n", "\xef\xbb\xbf",
                                   "? ",     "|",  ">",  "%YAML 1.2\n", "---\n"};
    const std::size_t n = s.size();
    switch (below(9)) {
      case 0:  // flip bits of a byte
        if (n) s[below(n)] ^= static_cast<char>(1u << below(8));
        break;
      case 1:  // insert random bytes (NUL and binary included)
        for (std::size_t k = 0, m = 1 + below(8); k < m; ++k)
          s.insert(below(n + 1), 1, static_cast<char>(below(256)));
        break;
      case 2:  // delete a range
        if (n) {
          const std::size_t at = below(n);
          s.erase(at, 1 + below(std::min<std::size_t>(n - at, 64)));
        }
        break;
      case 3:  // truncate
        s.resize(below(n + 1));
        break;
      case 4:  // duplicate a range (keys and lines given twice)
        if (n) {
          const std::size_t at = below(n), len = 1 + below(std::min<std::size_t>(n - at, 200));
          s.insert(below(n + 1), s.substr(at, len));
        }
        break;
      case 5: {  // replace a number with a hostile one
        const std::size_t at = s.find_first_of("0123456789", below(n + 1));
        if (at == std::string::npos) break;
        std::size_t end = at;
        while (end < s.size() && (std::isdigit(static_cast<unsigned char>(s[end])) ||
                                  s[end] == '.' || s[end] == 'e' || s[end] == '-'))
          ++end;
        s.replace(at, end - at, numbers[below(std::size(numbers))]);
        break;
      }
      case 6:  // a syntax token
        s.insert(below(n + 1), tokens[below(std::size(tokens))]);
        break;
      case 7: {  // splice a line from another input
        const std::string& o = pick();
        if (o.empty()) break;
        const std::size_t a = o.rfind('\n', below(o.size()));
        const std::size_t from = a == std::string::npos ? 0 : a + 1;
        const std::size_t to = o.find('\n', from);
        const std::string line =
            o.substr(from, to == std::string::npos ? std::string::npos : to - from + 1);
        const std::size_t b = s.rfind('\n', below(n + 1));
        s.insert(b == std::string::npos ? 0 : b + 1, line);
        break;
      }
      case 8:  // repeat the whole input (long and repetitive inputs)
        if (n < 20000) s += s;
        break;
    }
  }

  std::mt19937_64 rng_;
  std::vector<std::string> corpus_;
};

/// Runs `one` on mutated inputs for the time budget; `one` returns "" or why the input broke
/// the contract (then the input is saved and the test fails).
void fuzz(const std::string& target, std::vector<std::string> corpus,
          const std::function<std::string(const std::string&)>& one) {
  ASSERT_FALSE(corpus.empty());
  const std::uint64_t seed = fuzz_seed();
  Mutator m(seed, corpus);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(fuzz_seconds());
  long inputs = 0, accepted = 0;
  for (const std::string& c : corpus) {  // the corpus itself first
    const std::string why = one(c);
    ASSERT_TRUE(why.empty() || why == "accepted") << target << ": a corpus entry: " << why;
  }
  while (inputs < kMaxInputs && std::chrono::steady_clock::now() < end) {
    const std::string in = m.next();
    ++inputs;
    std::string why;
    try {
      why = one(in);
    } catch (const std::exception& e) {
      why = std::string("unexpected exception: ") + e.what();
    }
    if (why == "accepted") {
      ++accepted;
      why.clear();
    }
    if (!why.empty()) {
      const fs::path p =
          fs::temp_directory_path() / ("smactl-fuzz-" + target + "-" + std::to_string(seed) + "-" +
                                       std::to_string(inputs) + ".bin");
      std::ofstream(p, std::ios::binary) << in;
      FAIL() << target << " (seed " << seed << ", input " << inputs << ", saved in " << p.string()
             << "): " << smactl::input::escape(why, 400);
    }
  }
  std::cout << "[ fuzz     ] " << target << ": " << inputs << " inputs (" << accepted
            << " accepted), seed " << seed << "\n";
  EXPECT_GT(inputs, 100);
}

/// "" when the message is printable text; else what is wrong.
std::string printable(const std::string& msg) {
  if (msg.empty()) return "empty message";
  for (const char c : msg) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7f) return "message with a raw byte " + std::to_string(u) + ": " + msg;
  }
  return "";
}

std::vector<std::string> schedule_corpus() {
  std::vector<std::string> out;
  for (const char* rig : {"mass", "finger", "differential-per-wire"}) {
    const md::Rig r =
        md::resolve_rig(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/" + rig + ".yaml");
    tr::Schedule s;
    s.metadata = {
        {"rig", r.name}, {"sample_rate_Hz", "20"}, {"method", "inverse"}, {"preparation_s", "1"}};
    for (int k = 0; k < 12; ++k) s.time_s.push_back(k / 20.0);
    const md::VirtualRig vr(r);
    const rt::RuntimeConfig cfg = rt::runtime_config(vr);
    for (const auto& o : cfg.outputs) {
      s.ref_columns.push_back(o.name + "_" + o.file_unit);
      s.pred_columns.push_back(o.name + "_" + o.file_unit);
      s.ref.emplace_back(12, 0.5);
      s.pred.emplace_back(12, 0.25);
    }
    for (const auto& c : cfg.channels) {
      s.channels.push_back(c.name);
      s.current_A.emplace_back(12, 0.1);
    }
    std::ostringstream os;
    tr::write_schedule(os, s);
    out.push_back(os.str());
  }
  for (const std::string& c : files("currents", ".csv")) out.push_back(c);
  return out;
}

TEST(Fuzz, ScheduleCsv) {
  const md::VirtualRig vr(md::resolve_rig("mass"));
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  fuzz("schedule", schedule_corpus(), [&](const std::string& text) -> std::string {
    try {
      const tr::Schedule s = tr::parse_schedule(text, "fuzz.csv");
      rt::ScheduleData d = rt::schedule_data(s, cfg);  // a schedule for another rig is refused here
      rt::validate_schedule(cfg, d);
      return "accepted";
    } catch (const tr::CsvError& e) {
      return printable(e.what());
    } catch (const rt::ScheduleError& e) {
      return printable(e.what());
    }
  });
}

TEST(Fuzz, LogCsv) {
  fuzz("csv", files("logs", ".csv"), [](const std::string& text) -> std::string {
    try {
      tr::parse_csv(text, "fuzz.csv");
      return "accepted";
    } catch (const tr::CsvError& e) {
      return printable(e.what());
    }
  });
}

TEST(Fuzz, RigYaml) {
  const std::string base = std::string(SMACTL_SOURCE_DIR) + "/examples/rigs";
  fuzz("rig", files("rigs", ".yaml"), [&](const std::string& text) -> std::string {
    try {
      md::parse_rig(text, "fuzz.yaml", base);
      return "accepted";
    } catch (const md::RigError& e) {
      return printable(e.what());
    }
  });
}

TEST(Fuzz, MaterialYaml) {
  fuzz("material", files("materials", ".yaml"), [](const std::string& text) -> std::string {
    try {
      md::parse_material(text, "fuzz.yaml");
      return "accepted";
    } catch (const md::MaterialError& e) {
      return printable(e.what());
    }
  });
}

/// Valid protocol messages of a session, as raw datagrams: the mutators' corpus.
std::vector<std::string> message_corpus() {
  std::vector<std::string> out;
  std::uint32_t seq = 0;
  for (const auto op : {rt::remote::Op::hello, rt::remote::Op::start, rt::remote::Op::read,
                        rt::remote::Op::write, rt::remote::Op::zero, rt::remote::Op::bye}) {
    rt::remote::Message m;
    m.seq = ++seq;
    m.op = static_cast<std::uint16_t>(op);
    if (op == rt::remote::Op::write) {
      m.count = 1;
      m.values[0] = 0.2;
    }
    out.emplace_back(reinterpret_cast<const char*>(&m), rt::remote::wire_size(m));
  }
  return out;
}

/// A loopback UDP socket connected to 127.0.0.1:port (0: unconnected, bound to any port).
int udp_socket(int connect_port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(connect_port));
  if (connect_port)
    ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  else
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  return fd;
}

TEST(Fuzz, RigSimServerReceivesMutatedDatagrams) {
  rt::RigServerOptions o;
  o.port = 0;
  o.idle_exit_s = 0.3;  // ends once the fuzzing stops
  o.watchdog_s = 0.05;
  o.session_timeout_s = 0.05;
  std::atomic<int> port{0};
  std::ostringstream log;
  rt::RigServerStats stats;
  std::thread server([&] {
    stats = rt::serve_rig(
        md::resolve_rig("mass"), o, [&](int p) { port = p; }, log);
  });
  for (int i = 0; i < 500 && port == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_GT(port.load(), 0);
  const int fd = udp_socket(port);
  auto reply = std::make_unique<rt::remote::Message>();
  fuzz("rig-sim-server", message_corpus(), [&](const std::string& datagram) -> std::string {
    ::send(fd, datagram.data(), datagram.size(), 0);
    pollfd p{fd, POLLIN, 0};
    while (::poll(&p, 1, 2) > 0) {
      const ssize_t n = ::recv(fd, reply.get(), sizeof *reply, 0);
      if (n < 0) break;
      if (const char* why = rt::remote::check_received(*reply, static_cast<std::size_t>(n))) {
        return std::string("rig-sim sent a malformed reply: ") + why;
      }
    }
    return "";
  });
  ::close(fd);
  server.join();
  EXPECT_GT(stats.malformed, 0);
}

TEST(Fuzz, RemoteClientReceivesMutatedReplies) {
  // A fake server answers each request with a mutated version of a valid reply (and sometimes a
  // stray datagram first); the client runs whole sessions against it.
  const int fd = udp_socket(0);
  sockaddr_in a{};
  socklen_t alen = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &alen);
  const int port = ntohs(a.sin_port);
  std::atomic<bool> stop{false};
  std::mt19937_64 rng(fuzz_seed());
  std::thread server([&] {
    auto req = std::make_unique<rt::remote::Message>();
    auto rep = std::make_unique<rt::remote::Message>();
    Mutator bytes(fuzz_seed() + 1, {std::string(64, 'x')});
    while (!stop) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      sockaddr_in from{};
      socklen_t flen = sizeof from;
      const ssize_t n =
          ::recvfrom(fd, req.get(), sizeof *req, 0, reinterpret_cast<sockaddr*>(&from), &flen);
      if (n < static_cast<ssize_t>(rt::remote::kHeaderSize)) continue;
      *rep = rt::remote::Message{};
      rep->seq = req->seq;
      rep->op = req->op;
      if (req->op == static_cast<std::uint16_t>(rt::remote::Op::hello)) {
        rep->count = 4;
        rep->values[0] = 1;
        rep->values[1] = 1;
        rep->values[3] = 20;
        const char text[] = "rig=mass\ndiagnostics=\n";
        std::memcpy(rep->text, text, sizeof text - 1);
        rep->text_size = sizeof text - 1;
      } else if (req->op == static_cast<std::uint16_t>(rt::remote::Op::read) ||
                 req->op == static_cast<std::uint16_t>(rt::remote::Op::write)) {
        rep->count = 1;
        rep->values[0] = 0.001;
      }
      std::string d(reinterpret_cast<const char*>(rep.get()),
                    std::min(rt::remote::wire_size(*rep), sizeof *rep));
      // mutate a header field or the bytes, keeping the seq most of the time so the client is not
      // left waiting
      std::uniform_int_distribution<int> pick(0, 7);
      auto* h = reinterpret_cast<rt::remote::Message*>(d.data());
      switch (pick(rng)) {
        case 0:
          h->count = static_cast<std::uint16_t>(rng());
          break;
        case 1:
          h->text_size = static_cast<std::uint16_t>(rng());
          break;
        case 2:
          h->status = static_cast<std::uint16_t>(rng() % 10);
          break;
        case 3: {  // truncated; a datagram shorter than the header is dropped unseen, so the valid
                   // one follows
          const std::string valid = d;
          d.resize(rng() % (d.size() + 1));
          if (d.size() < rt::remote::kHeaderSize) {
            ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&from), flen);
            d = valid;
          }
          break;
        }
        case 4:
          d.resize(sizeof(rt::remote::Message), '\x7f');
          break;
        case 5: {
          std::string junk = bytes.next();
          ::sendto(fd, junk.data(), junk.size(), 0, reinterpret_cast<sockaddr*>(&from), flen);
          break;
        }
        case 6:
          if (d.size() > rt::remote::kHeaderSize)
            d[rt::remote::kHeaderSize + rng() % (d.size() - rt::remote::kHeaderSize)] ^= 0x40;
          break;
        default:
          break;  // a valid reply
      }
      ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&from), flen);
    }
  });
  const md::VirtualRig vr(md::resolve_rig("mass"));
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(fuzz_seconds());
  long sessions = 0, calls = 0;
  while (std::chrono::steady_clock::now() < end && sessions < kMaxInputs) {
    ++sessions;
    auto daq = std::make_unique<rt::RemoteDaq>("127.0.0.1", port, 0.02);
    if (daq->open() != rt::DaqStatus::ok || daq->configure(cfg) != rt::DaqStatus::ok ||
        daq->start() != rt::DaqStatus::ok) {
      EXPECT_EQ(printable(daq->error_message()), "") << "session " << sessions;
      continue;
    }
    double y[1], cur[1] = {0.1}, w[1];
    for (int k = 0; k < 20; ++k, ++calls) {
      if (daq->read(y) != rt::DaqStatus::ok) {
        EXPECT_EQ(printable(daq->error_message()), "");
      }
      if (daq->write(cur, w) != rt::DaqStatus::ok) {
        EXPECT_EQ(printable(daq->error_message()), "");
      }
    }
    daq->close();
  }
  stop = true;
  server.join();
  ::close(fd);
  std::cout << "[ fuzz     ] remote client: " << sessions << " sessions, " << calls
            << " read/write pairs\n";
  EXPECT_GT(sessions, 10);
}

}  // namespace
