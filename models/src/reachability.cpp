#include <smactl/models/plant.hpp>
#include <smactl/models/reachability.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace smactl::models {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

}  // namespace

RigReach rig_reach(const Rig& rig) {
  RigReach r;
  const std::unique_ptr<Plant> plant = make_plant(rig, false);
  const std::vector<OutputInfo>& outs = plant->outputs();
  std::vector<double> y(outs.size());
  plant->outputs_si(y);
  for (std::size_t i = 0; i < outs.size(); ++i) {
    OutputReach o;
    o.column = outs[i].name + "_" + outs[i].file_unit;
    o.file_per_si = outs[i].file_per_si;
    o.rest = o.hot = o.lo = o.hi = y[i] * outs[i].file_per_si;
    r.outputs.push_back(o);
  }
  if (!plant->is_wire_driven()) {
    r.note = "the reach of rig '" + rig.name + "' (" + to_string(rig.type) +
             ", embedded wires) is not computed: its references are not checked";
    return r;
  }
  r.computed = true;
  const double dt = 1.0 / rig.sample_rate_Hz;
  const int n_settle = static_cast<int>(std::ceil(6.0 * rig.wire.tau_s / dt));
  // 2.39 in steady state: theta = theta_amb + c I^2
  const double rise_K = rig.limits.max_temperature_C - rig.ambient_C;
  const double i_temp = std::sqrt(std::max(0.0, rise_K) / rig.wire.c_K_per_A2);
  const double i_hot = std::min(rig.limits.max_current_A, i_temp);
  const std::string hot_state =
      i_hot < rig.limits.max_current_A
          ? "wire held at " + num(rig.limits.max_temperature_C) + " C (" + num(i_hot) + " A)"
          : "wire at the current limit " + num(i_hot) + " A (" +
                num(rig.ambient_C + rig.wire.c_K_per_A2 * i_hot * i_hot) + " C)";
  const std::vector<ChannelInfo>& ch = plant->channels();
  const bool single = ch.size() == 1 && !ch[0].is_signed;
  std::vector<double> current(ch.size(), 0.0);
  for (std::size_t c = 0; c < ch.size(); ++c) {
    for (const double sign : {1.0, -1.0}) {
      if (sign < 0 && !ch[c].is_signed) continue;
      plant->reset();
      std::fill(current.begin(), current.end(), 0.0);
      current[c] = sign * i_hot;
      for (int k = 0; k < n_settle; ++k) plant->advance(current, dt);
      plant->outputs_si(y);
      for (std::size_t i = 0; i < outs.size(); ++i) {
        OutputReach& o = r.outputs[i];
        const double v = y[i] * outs[i].file_per_si;
        o.lo = std::min(o.lo, v);
        o.hi = std::max(o.hi, v);
        if (single) {
          o.hot = v;
          o.hot_state = hot_state;
        }
      }
      if (!single) continue;
      // free cooling back toward rest
      std::fill(current.begin(), current.end(), 0.0);
      std::vector<double> prev = y;
      for (int k = 0; k < n_settle; ++k) {
        plant->advance(current, dt);
        plant->outputs_si(y);
        for (std::size_t i = 0; i < outs.size(); ++i) {
          OutputReach& o = r.outputs[i];
          const double toward_rest = o.rest >= o.hot ? 1.0 : -1.0;
          const double a = prev[i] * outs[i].file_per_si, b = y[i] * outs[i].file_per_si;
          o.cooling_position.push_back(0.5 * (a + b));
          o.cooling_speed.push_back(toward_rest * (b - a) / dt);
        }
        prev = y;
      }
    }
  }
  if (!single) {
    r.note = "rig '" + rig.name + "' has " +
             (ch.size() > 1 ? "several channels" : "a signed channel") +
             ": the cooling speed toward rest is not checked (an antagonist can pull back)";
  }
  return r;
}

std::string UnreachableSpan::text() const {
  const std::string unit = column.substr(column.find('_') + 1);
  const std::string span = num(from_s) + "-" + num(to_s) + " s";
  switch (kind) {
    case past_rest:
      return span + ": beyond the rest state (cold, no current) " + num(limit) + " " + unit +
             " by up to " + num(worst) + " " + unit;
    case past_hot:
      return span + ": beyond the hottest state the limits allow " + num(limit) + " " + unit +
             " by up to " + num(worst) + " " + unit;
    case outside_range:
      return span + ": outside the reachable range, past " + num(limit) + " " + unit +
             " by up to " + num(worst) + " " + unit;
    case faster_than_cooling:
      return span + ": toward rest at up to " + num(worst) + " " + unit +
             "/s where free cooling gives " + num(limit) + " " + unit + "/s";
  }
  return span;
}

std::vector<UnreachableSpan> unreachable_spans(const RigReach& reach,
                                               const std::vector<double>& time_s,
                                               const std::vector<std::vector<double>>& ref) {
  std::vector<UnreachableSpan> out;
  if (!reach.computed) return out;
  const std::size_t n = time_s.size();
  for (std::size_t i = 0; i < reach.outputs.size() && i < ref.size(); ++i) {
    const OutputReach& o = reach.outputs[i];
    const std::vector<double>& r = ref[i];
    if (r.size() != n || n == 0) continue;
    const double range = o.hi - o.lo;
    const double tol = 1e-3 * std::max(range, 1e-12);  // a sensor step, not a violation
    const bool single = !o.cooling_position.empty();
    const double toward_rest = o.rest >= o.hot ? 1.0 : -1.0;
    // per sample: its kind (or none), how far, the limit
    std::vector<int> kind(n, -1);
    std::vector<double> by(n, 0), lim(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      if (r[k] > o.hi + tol || r[k] < o.lo - tol) {
        const bool above = r[k] > o.hi;
        const double end = above ? o.hi : o.lo;
        by[k] = std::abs(r[k] - end);
        lim[k] = end;
        if (!single)
          kind[k] = UnreachableSpan::outside_range;
        else
          kind[k] = (std::abs(end - o.rest) <= std::abs(end - o.hot)) ? UnreachableSpan::past_rest
                                                                      : UnreachableSpan::past_hot;
        continue;
      }
      if (!single || n < 2) continue;
      const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 < n ? k + 1 : k;
      const double v = toward_rest * (r[b] - r[a]) / (time_s[b] - time_s[a]);
      if (v <= 0) continue;
      // free cooling's fastest speed near this position (within 5 % of the range)
      double v_cool = 0;
      for (std::size_t j = 0; j < o.cooling_position.size(); ++j) {
        if (std::abs(o.cooling_position[j] - r[k]) <= 0.05 * range)
          v_cool = std::max(v_cool, o.cooling_speed[j]);
      }
      if (v > 1.1 * v_cool + 1e-3 * range) {
        kind[k] = UnreachableSpan::faster_than_cooling;
        by[k] = v;
        lim[k] = v_cool;
      }
    }
    for (std::size_t k = 0; k < n;) {
      if (kind[k] < 0) {
        ++k;
        continue;
      }
      UnreachableSpan s;
      s.column = o.column;
      s.kind = static_cast<UnreachableSpan::Kind>(kind[k]);
      s.from_s = time_s[k];
      s.limit = lim[k];
      std::size_t j = k;
      for (; j < n && kind[j] == kind[k]; ++j) {
        if (by[j] > s.worst) {
          s.worst = by[j];
          if (s.kind == UnreachableSpan::faster_than_cooling) s.limit = lim[j];
        }
      }
      s.to_s = time_s[j - 1];
      out.push_back(s);
      k = j;
    }
  }
  return out;
}

std::vector<UnreachableSpan> unreachable_spans_si(
    const RigReach& reach, const std::vector<double>& time_s,
    const std::vector<std::vector<double>>& outputs_si) {
  std::vector<std::vector<double>> ref(outputs_si.size());
  for (std::size_t i = 0; i < outputs_si.size() && i < reach.outputs.size(); ++i) {
    for (double x : outputs_si[i]) ref[i].push_back(x * reach.outputs[i].file_per_si);
  }
  return unreachable_spans(reach, time_s, ref);
}

}  // namespace smactl::models
