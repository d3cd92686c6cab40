#include <smactl/runtime/config.hpp>

#include <cmath>
#include <stdexcept>

namespace smactl::runtime {

const char* to_string(Policy p) {
  switch (p) {
    case Policy::warn: return "warn";
    case Policy::hold: return "hold";
    case Policy::stop: return "stop";
  }
  return "?";
}

Policy parse_policy(const std::string& t, const std::string& where) {
  if (t == "warn") return Policy::warn;
  if (t == "hold") return Policy::hold;
  if (t == "stop") return Policy::stop;
  throw std::invalid_argument(where + ": policy '" + t + "' is not one of warn, hold, stop");
}

const char* to_string(ControllerMode m) {
  switch (m) {
    case ControllerMode::open_loop: return "ol";
    case ControllerMode::pi: return "pi";
    case ControllerMode::open_loop_pi: return "ol+pi";
  }
  return "?";
}

ControllerMode parse_controller_mode(const std::string& t) {
  if (t == "ol") return ControllerMode::open_loop;
  if (t == "pi") return ControllerMode::pi;
  if (t == "ol+pi") return ControllerMode::open_loop_pi;
  throw std::invalid_argument("--controller: '" + t + "' is not one of ol, pi, ol+pi");
}

const char* to_string(PiReference r) {
  switch (r) {
    case PiReference::automatic: return "auto";
    case PiReference::desired: return "desired";
    case PiReference::planned: return "planned";
  }
  return "?";
}

PiReference parse_pi_reference(const std::string& t) {
  if (t == "auto") return PiReference::automatic;
  if (t == "desired") return PiReference::desired;
  if (t == "planned") return PiReference::planned;
  throw std::invalid_argument("--pi-reference: '" + t + "' is not one of auto, desired, planned");
}

void RuntimeConfig::check() const {
  const std::string who = "runtime configuration of rig '" + rig_name + "'";
  if (!(sample_rate_Hz > 0) || !std::isfinite(sample_rate_Hz)) {
    throw std::invalid_argument(who + ": sample_rate_Hz " + std::to_string(sample_rate_Hz) +
                                " must be a positive number");
  }
  if (outputs.empty() || channels.empty()) {
    throw std::invalid_argument(who + ": needs at least one output and one channel, got " +
                                std::to_string(outputs.size()) + " and " +
                                std::to_string(channels.size()));
  }
  for (const ChannelConfig& c : channels) {
    if (!(c.max_current_A > 0) || !std::isfinite(c.max_current_A)) {
      throw std::invalid_argument(who + ": channel '" + c.name + "': max_current_A " +
                                  std::to_string(c.max_current_A) + " must be > 0");
    }
    if (c.output < 0 || c.output >= static_cast<int>(outputs.size())) {
      throw std::invalid_argument(who + ": channel '" + c.name + "' acts on output " +
                                  std::to_string(c.output) + ", expected 0.." +
                                  std::to_string(outputs.size() - 1));
    }
    if (c.kp < 0 || !(c.ti_s > 0)) {
      throw std::invalid_argument(who + ": channel '" + c.name + "': kp " + std::to_string(c.kp) +
                                  " must be >= 0 and ti_s " + std::to_string(c.ti_s) + " > 0");
    }
  }
  if (safety.stuck_ticks < 2 || safety.max_overruns < 0) {
    throw std::invalid_argument(who + ": safety.stuck_ticks must be >= 2 and max_overruns >= 0");
  }
}

}  // namespace smactl::runtime
