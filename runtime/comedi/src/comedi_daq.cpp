#include <smactl/runtime/comedi_convert.hpp>
#include <smactl/runtime/comedi_daq.hpp>

#include <comedilib.h>

#include <sys/ioctl.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace smactl::runtime {

namespace {

/// One mapped analog channel with its converter polynomial and scaling.
struct Channel {
  DaqChannelMap map;
  double file_per_si = 1;  ///< inputs: file units per SI unit; outputs: 1 (A)
  lsampl_t maxdata = 0;
  comedi_polynomial_t poly{};  ///< raw -> volts (inputs) or volts -> raw (outputs)
  comedi_polynomial_t back{};  ///< outputs: raw -> volts (what was written)
  comedi_convert::Polynomial from_volts;  ///< outputs: poly, for the clamped conversion
  lsampl_t zero_raw = 0;                  ///< outputs: the code of zero current
};

comedi_convert::Polynomial copy(const comedi_polynomial_t& p) {
  comedi_convert::Polynomial c;
  for (int i = 0; i < 4; ++i) c.coefficients[i] = p.coefficients[i];
  c.expansion_origin = p.expansion_origin;
  c.order = p.order;
  return c;
}

const char* err() { return comedi_strerror(comedi_errno()); }

}  // namespace

struct ComediDaq::Impl {
  comedi_t* dev = nullptr;
  comedi_calibration_t* cal = nullptr;
  std::vector<Channel> in, out;
  // signal_safe_zero(): one INSN_WRITE of each output's zero code, built at configure and never
  // resized after, for a bare ioctl on the device's descriptor (no library call, no allocation).
  int fd = -1;
  std::vector<lsampl_t> zero_data;
  std::vector<comedi_insn> zero_insns;
  std::atomic<bool> armed{false};
};

std::string comedi_device(const std::string& spec, const std::string& rig_device) {
  if (spec.rfind("comedi:", 0) == 0 && spec.size() > 7) return spec.substr(7);
  if (spec == "comedi" && !rig_device.empty()) return rig_device;
  throw std::invalid_argument("--daq '" + spec +
                              "': expected comedi:/dev/comediN (or `comedi` with daq.device in the rig file)");
}

ComediDaq::ComediDaq(std::string device) : device_(std::move(device)), impl_(std::make_unique<Impl>()) {}

ComediDaq::~ComediDaq() { do_close(); }

DaqStatus ComediDaq::do_open() {
  comedi_loglevel(0);  // errors are reported through our messages, not printed by the library
  impl_->dev = comedi_open(device_.c_str());
  if (!impl_->dev) {
    return fail(DaqStatus::no_device, "comedi: cannot open %s: %s (is a DAQ card installed and its comedi driver "
                "loaded? `smactl run --daq sim` runs without hardware)", device_.c_str(), err());
  }
  return DaqStatus::ok;
}

DaqStatus ComediDaq::do_configure(const RuntimeConfig& cfg) {
  Impl& m = *impl_;
  m.in.clear();
  m.out.clear();
  if (!cfg.calibration_file.empty()) {
    m.cal = comedi_parse_calibration_file(cfg.calibration_file.c_str());
    if (!m.cal) {
      return fail(DaqStatus::config_error, "comedi: cannot read calibration file %s (daq.calibration_file)",
                  cfg.calibration_file.c_str());
    }
  }
  const auto setup = [&](const DaqChannelMap& map, const std::string& what, int type, bool input,
                         Channel& ch) -> DaqStatus {
    ch.map = map;
    if (map.subdevice < 0) {
      return fail(DaqStatus::config_error, "comedi: %s has no subdevice in the rig file's daq section", what.c_str());
    }
    const int t = comedi_get_subdevice_type(m.dev, static_cast<unsigned>(map.subdevice));
    if (t != type) {
      return fail(DaqStatus::config_error, "comedi %s: %s: subdevice %d is not an analog %s (type %d)",
                  device_.c_str(), what.c_str(), map.subdevice, input ? "input" : "output", t);
    }
    const int n = comedi_get_n_channels(m.dev, static_cast<unsigned>(map.subdevice));
    if (map.channel < 0 || map.channel >= n) {
      return fail(DaqStatus::config_error, "comedi %s: %s: channel %d, subdevice %d has 0..%d", device_.c_str(),
                  what.c_str(), map.channel, map.subdevice, n - 1);
    }
    const auto sd = static_cast<unsigned>(map.subdevice), c = static_cast<unsigned>(map.channel),
               r = static_cast<unsigned>(map.range);
    const int nr = comedi_get_n_ranges(m.dev, sd, c);
    if (map.range < 0 || map.range >= nr) {
      return fail(DaqStatus::config_error, "comedi %s: %s: range %d, the channel has 0..%d", device_.c_str(),
                  what.c_str(), map.range, nr - 1);
    }
    ch.maxdata = comedi_get_maxdata(m.dev, sd, c);
    const comedi_conversion_direction dir = input ? COMEDI_TO_PHYSICAL : COMEDI_FROM_PHYSICAL;
    // calibration: a given file; the device's default for soft-calibrated boards; else hardware
    int rc = -1;
    const bool soft = (comedi_get_subdevice_flags(m.dev, sd) & SDF_SOFT_CALIBRATED) != 0;
    if (!m.cal && soft) {
      if (char* path = comedi_get_default_calibration_path(m.dev)) {
        m.cal = comedi_parse_calibration_file(path);
        std::free(path);
      }
    }
    if (m.cal && soft) {
      rc = comedi_get_softcal_converter(sd, c, r, dir, m.cal, &ch.poly);
      if (!input) comedi_get_softcal_converter(sd, c, r, COMEDI_TO_PHYSICAL, m.cal, &ch.back);
    } else {
      rc = comedi_get_hardcal_converter(m.dev, sd, c, r, dir, &ch.poly);
      if (!input) comedi_get_hardcal_converter(m.dev, sd, c, r, COMEDI_TO_PHYSICAL, &ch.back);
    }
    if (rc < 0) {
      return fail(DaqStatus::config_error, "comedi %s: %s: no calibration converter for subdevice %d channel %d "
                  "range %d: %s", device_.c_str(), what.c_str(), map.subdevice, map.channel, map.range, err());
    }
    return DaqStatus::ok;
  };
  // outputs: the currents the channel may command, and zero, must lie inside the AO range
  const auto fit = [&](const ChannelConfig& c, const std::string& what, Channel& ch) -> DaqStatus {
    ch.from_volts = copy(ch.poly);
    const comedi_range* rg = comedi_get_range(m.dev, static_cast<unsigned>(c.daq.subdevice),
                                              static_cast<unsigned>(c.daq.channel), static_cast<unsigned>(c.daq.range));
    if (!rg) {
      return fail(DaqStatus::config_error, "comedi %s: %s: range %d: %s", device_.c_str(), what.c_str(), c.daq.range,
                  err());
    }
    const std::string why = comedi_convert::check_output_range(device_ + ": " + what, c.daq.range, rg->min, rg->max,
                                                               c.daq, c.max_current_A, c.is_signed);
    if (!why.empty()) return fail(DaqStatus::config_error, "comedi %s", why.c_str());
    ch.zero_raw = comedi_convert::raw_from_volts(comedi_convert::volts_for_current(0, c.daq), ch.from_volts,
                                                 ch.maxdata, 0);
    return DaqStatus::ok;
  };
  for (const OutputConfig& o : cfg.outputs) {
    Channel ch;
    ch.file_per_si = o.file_per_si;
    const DaqStatus s = setup(o.daq, "input '" + o.name + "' (daq.inputs." + o.name + ")", COMEDI_SUBD_AI, true, ch);
    if (s != DaqStatus::ok) return s;
    m.in.push_back(ch);
  }
  for (const ChannelConfig& c : cfg.channels) {
    Channel ch;
    const std::string what = "output '" + c.name + "' (daq.outputs." + c.name + ")";
    DaqStatus s = setup(c.daq, what, COMEDI_SUBD_AO, false, ch);
    if (s == DaqStatus::ok) s = fit(c, what, ch);
    if (s != DaqStatus::ok) return s;
    m.out.push_back(ch);
  }
  m.armed = false;
  m.fd = comedi_fileno(m.dev);
  m.zero_data.clear();
  for (const Channel& ch : m.out) m.zero_data.push_back(ch.zero_raw);
  m.zero_insns.assign(m.out.size(), comedi_insn{});
  for (std::size_t i = 0; i < m.out.size(); ++i) {
    comedi_insn& insn = m.zero_insns[i];
    insn.insn = INSN_WRITE;
    insn.n = 1;
    insn.data = &m.zero_data[i];
    insn.subdev = static_cast<unsigned>(m.out[i].map.subdevice);
    insn.chanspec = CR_PACK(m.out[i].map.channel, m.out[i].map.range, m.out[i].map.aref);
  }
  m.armed = m.fd >= 0;
  return DaqStatus::ok;
}

bool ComediDaq::signal_safe_zero() noexcept {
  if (!impl_ || !impl_->armed.load()) return false;
  bool all = true;
  for (comedi_insn& insn : impl_->zero_insns) {
    if (ioctl(impl_->fd, COMEDI_INSN, &insn) < 0) all = false;  // what comedi_data_write does
  }
  return all;
}

DaqStatus ComediDaq::do_read(std::span<double> y) {
  for (std::size_t i = 0; i < impl_->in.size(); ++i) {
    const Channel& ch = impl_->in[i];
    lsampl_t raw = 0;
    if (comedi_data_read(impl_->dev, static_cast<unsigned>(ch.map.subdevice), static_cast<unsigned>(ch.map.channel),
                         static_cast<unsigned>(ch.map.range), static_cast<unsigned>(ch.map.aref), &raw) < 0) {
      return fail(DaqStatus::read_error, "comedi %s: read of subdevice %d channel %d failed: %s", device_.c_str(),
                  ch.map.subdevice, ch.map.channel, err());
    }
    if (raw == 0 || raw == ch.maxdata) {
      // the converter is at the end of its range: the sensor is beyond what this range measures
      return fail(DaqStatus::read_error, "comedi %s: subdevice %d channel %d saturated (raw %u)", device_.c_str(),
                  ch.map.subdevice, ch.map.channel, raw);
    }
    const double volts = comedi_to_physical(raw, &ch.poly);
    y[i] = (ch.map.offset + ch.map.per_volt * volts) / ch.file_per_si;
  }
  return DaqStatus::ok;
}

DaqStatus ComediDaq::do_write(std::span<const double> current_A, std::span<double> written_A) {
  for (std::size_t i = 0; i < impl_->out.size(); ++i) {
    const Channel& ch = impl_->out[i];
    const double volts = comedi_convert::volts_for_current(current_A[i], ch.map);
    const lsampl_t raw = comedi_convert::raw_from_volts(volts, ch.from_volts, ch.maxdata, ch.zero_raw);
    if (comedi_data_write(impl_->dev, static_cast<unsigned>(ch.map.subdevice), static_cast<unsigned>(ch.map.channel),
                          static_cast<unsigned>(ch.map.range), static_cast<unsigned>(ch.map.aref), raw) < 0) {
      return fail(DaqStatus::write_error, "comedi %s: write to subdevice %d channel %d failed: %s", device_.c_str(),
                  ch.map.subdevice, ch.map.channel, err());
    }
    written_A[i] = ch.map.offset + ch.map.per_volt * comedi_to_physical(raw, &ch.back);
  }
  return DaqStatus::ok;
}

DaqStatus ComediDaq::do_zero() {
  DaqStatus worst = DaqStatus::ok;
  for (const Channel& ch : impl_->out) {
    const lsampl_t raw = ch.zero_raw;
    if (comedi_data_write(impl_->dev, static_cast<unsigned>(ch.map.subdevice), static_cast<unsigned>(ch.map.channel),
                          static_cast<unsigned>(ch.map.range), static_cast<unsigned>(ch.map.aref), raw) < 0) {
      worst = fail(DaqStatus::write_error, "comedi %s: zeroing subdevice %d channel %d failed: %s", device_.c_str(),
                   ch.map.subdevice, ch.map.channel, err());
    }
  }
  return worst;
}

void ComediDaq::do_close() {
  if (!impl_) return;
  impl_->armed = false;
  if (impl_->cal) comedi_cleanup_calibration(impl_->cal);
  impl_->cal = nullptr;
  if (impl_->dev) comedi_close(impl_->dev);
  impl_->dev = nullptr;
}

}  // namespace smactl::runtime
