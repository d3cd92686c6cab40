// Linearised rig models, margins, bandwidth and gain-margin PI tuning
// (optimizer/linear_models.hpp; thesis §3.2.1, §3.3.1, §3.4.2, §4.5.2; docs/tuning.md).
// Properties against closed forms (tolerances from the bisection, 1e-9 or tighter), then the
// thesis's theoretical gains, bandwidths and resonances with the Table 3.2 moduli and the rig
// files (tolerance 10 %, the brief's; every number found is printed).
#include <smactl/models/rig.hpp>
#include <smactl/models/thesis_wire.hpp>
#include <smactl/optimizer/linear_models.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace smactl::optimizer {
namespace {

namespace md = smactl::models;

constexpr double kDeg = 180.0 / std::numbers::pi;

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

// ----------------------------------------------------------------------------- textbook loops

TEST(MarginTextbook, ThirdOrderWithIntegratorHasGainMargin6OverKAtSqrt2) {
  // L = K / (s (s + 1)(s + 2)): phase -180 deg at omega = sqrt(2), |L| = K / 6 there, so the
  // gain margin is 6 / K (closed form; Routh-Hurwitz gives the same ultimate gain 6).
  // Gain crossover: omega^2 (omega^2 + 1)(omega^2 + 4) = K^2, a cubic in x = omega^2 solved
  // here by Cardano; phase margin 90 deg - atan(omega) - atan(omega / 2). Tolerance 1e-9.
  for (const double K : {0.5, 1.0, 2.0, 4.0}) {
    const TransferFunction L({K}, {0.0, 2.0, 3.0, 1.0});
    const LoopMargins m = loop_margins(L);
    EXPECT_NEAR(m.gain_margin, 6.0 / K, 1e-9 * 6.0 / K) << "K " << K;
    EXPECT_NEAR(m.phase_crossover_rad_per_s, std::sqrt(2.0), 1e-9) << "K " << K;
    // x^3 + 5 x^2 + 4 x - K^2 = 0 -> depressed t^3 + p t + q with x = t - 5/3
    const double a = 5.0, b = 4.0, c = -K * K;
    const double p = b - a * a / 3.0, q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + c;
    const double disc = q * q / 4.0 + p * p * p / 27.0;
    double x = 0;      // the one positive root (Descartes: one sign change)
    if (disc > 0.0) {  // Cardano: one real root
      x = std::cbrt(-q / 2.0 + std::sqrt(disc)) + std::cbrt(-q / 2.0 - std::sqrt(disc)) - a / 3.0;
    } else {  // three real roots: trigonometric form
      for (int k = 0; k < 3; ++k) {
        const double t = 2.0 * std::sqrt(-p / 3.0) *
                         std::cos(std::acos(1.5 * q / p * std::sqrt(-3.0 / p)) / 3.0 -
                                  2.0 * std::numbers::pi * k / 3.0);
        x = std::max(x, t - a / 3.0);
      }
    }
    ASSERT_GT(x, 0.0);
    const double wc = std::sqrt(x);
    EXPECT_NEAR(m.gain_crossover_rad_per_s, wc, 1e-9 * wc) << "K " << K;
    EXPECT_NEAR(m.phase_margin_deg, 90.0 - kDeg * (std::atan(wc) + std::atan(wc / 2.0)), 1e-9)
        << "K " << K;
  }
  // K = 6: on the verge (gain margin 1, phase margin 0)
  const LoopMargins verge = loop_margins(TransferFunction({6.0}, {0.0, 2.0, 3.0, 1.0}));
  EXPECT_NEAR(verge.gain_margin, 1.0, 1e-9);
  EXPECT_NEAR(verge.phase_margin_deg, 0.0, 1e-6);
}

TEST(MarginTextbook, SecondOrderWithIntegratorHasNoPhaseCrossover) {
  // L = K / (s (s + 1)): the phase tends to -180 deg but never reaches it, so the gain margin
  // is infinite; gain crossover omega_c^2 = (sqrt(1 + 4 K^2) - 1) / 2, phase margin
  // 90 deg - atan(omega_c) (closed form). Tolerance 1e-9.
  const double K = 3.0;
  const LoopMargins m = loop_margins(TransferFunction({K}, {0.0, 1.0, 1.0}));
  EXPECT_TRUE(std::isinf(m.gain_margin));
  EXPECT_TRUE(std::isnan(m.phase_crossover_rad_per_s));
  const double wc = std::sqrt((std::sqrt(1.0 + 4.0 * K * K) - 1.0) / 2.0);
  EXPECT_NEAR(m.gain_crossover_rad_per_s, wc, 1e-9 * wc);
  EXPECT_NEAR(m.phase_margin_deg, 90.0 - kDeg * std::atan(wc), 1e-9);
  // and a loop that never reaches |L| = 1 has an infinite phase margin
  const LoopMargins small = loop_margins(TransferFunction({0.5}, {1.0, 1.0}));
  EXPECT_TRUE(std::isinf(small.phase_margin_deg));
  EXPECT_TRUE(std::isinf(small.gain_margin));
}

TEST(MarginTextbook, FirstOrderClosedLoopBandwidthIsOneOverT) {
  // |1 / (j omega T + 1)| = 1 / sqrt(2) at omega = 1 / T exactly. Tolerance 1e-9.
  for (const double T : {1e-3, 0.25, 4.0, 300.0}) {
    EXPECT_NEAR(closed_loop_bandwidth_rad_per_s(TransferFunction({1.0}, {1.0, T})), 1.0 / T,
                1e-9 / T)
        << "T " << T;
  }
  // The same as the closed loop of L = 1 / (T s) (3.9).
  EXPECT_NEAR(closed_loop_bandwidth_rad_per_s(TransferFunction({1.0}, {0.0, 2.0}).closed_loop()),
              0.5, 1e-9);
  // Relative to the steady-state value, not to 1: 5 / (T s + 1).
  EXPECT_NEAR(closed_loop_bandwidth_rad_per_s(TransferFunction({5.0}, {1.0, 2.0})), 0.5, 1e-9);
}

TEST(MarginTextbook, SecondOrderBandwidthMatchesTheClosedForm) {
  // wn^2 / (s^2 + 2 zeta wn s + wn^2): omega_b = wn sqrt(1 - 2 zeta^2 + sqrt(4 zeta^4 -
  // 4 zeta^2 + 2)) (closed form), also for a resonant zeta = 0.1. Tolerance 1e-9.
  for (const double zeta : {0.1, 0.5, 0.707, 2.0}) {
    const double wn = 7.0;
    const TransferFunction g({wn * wn}, {wn * wn, 2.0 * zeta * wn, 1.0});
    const double z2 = zeta * zeta;
    const double expected =
        wn * std::sqrt(1.0 - 2.0 * z2 + std::sqrt(4.0 * z2 * z2 - 4.0 * z2 + 2.0));
    EXPECT_NEAR(closed_loop_bandwidth_rad_per_s(g), expected, 1e-9 * expected) << "zeta " << zeta;
  }
}

// ----------------------------------------------------------------------------- algebra, Bode

TEST(LinearModels, TransferFunctionAlgebraMatchesDirectEvaluation) {
  const LinearPlant p{250 * 0.39, 4.0, 1.63, 7.0, 974.8};
  const md::PiGains g{72.0, 4.0};
  const TransferFunction L = pi_controller(g) * p.transfer_function();
  for (const double w : {1e-3, 0.3, 24.0, 500.0}) {
    const std::complex<double> s(0.0, w);
    const std::complex<double> Gs =
        p.gain / ((p.tau_s * s + 1.0) * (p.inertia * s * s + p.damping * s + p.stiffness));
    const std::complex<double> Gc = g.kp * (g.ti_s * s + 1.0) / (g.ti_s * s);  // 3.8
    EXPECT_LT(std::abs(p.transfer_function().at_frequency(w) - Gs), 1e-13 * std::abs(Gs));
    EXPECT_LT(std::abs(L.at_frequency(w) - Gc * Gs), 1e-12 * std::abs(Gc * Gs));
    const std::complex<double> cl = Gc * Gs / (1.0 + Gc * Gs);  // 3.9
    EXPECT_LT(std::abs(L.closed_loop().at_frequency(w) - cl), 1e-12 * std::abs(cl));
  }
  EXPECT_DOUBLE_EQ(p.static_gain(), 250 * 0.39 / 974.8);
  EXPECT_DOUBLE_EQ(p.resonance_rad_per_s(), std::sqrt(974.8 / 1.63));
}

TEST(LinearModels, PiClosedLoopHasUnitSteadyStateGain) {
  // The integrator of 3.8 removes the steady-state error: |G_cl(0)| = 1 exactly, for any
  // plant with a finite static gain and any tau_i.
  const LinearPlant p{250 * 0.09, 4.0, 1.63, 7.0, 5512.6};
  for (const double ti : {0.5, 4.0, 40.0}) {
    const TransferFunction cl = (pi_controller({100.0, ti}) * p.transfer_function()).closed_loop();
    EXPECT_EQ(cl.steady_state_gain(), 1.0) << "ti " << ti;
    EXPECT_NEAR(std::abs(cl.at_frequency(1e-9)), 1.0, 1e-9);
  }
  // and the plant alone has its static gain there
  EXPECT_DOUBLE_EQ(p.transfer_function().steady_state_gain(), p.static_gain());
}

TEST(LinearModels, BodePhaseIsUnwrappedThroughTheResonance) {
  // A third-order plant: 0 dB slope, then -20 and -60 dB/decade; the phase falls continuously
  // from 0 to -270 deg (-90 at the thermal corner 1/tau, -180 at the resonance).
  const LinearPlant p{1.0, 4.0, 1.63, 7.0, 974.8};
  const std::vector<double> w = log_frequency_grid(1e-6, 1e5, 50);
  EXPECT_EQ(w.size(), 551u);
  EXPECT_DOUBLE_EQ(w.front(), 1e-6);
  EXPECT_DOUBLE_EQ(w.back(), 1e5);
  const std::vector<BodePoint> b = bode(p.transfer_function(), w);
  EXPECT_NEAR(b.front().phase_deg, 0.0, 0.01);
  EXPECT_NEAR(b.back().phase_deg, -270.0, 0.1);
  EXPECT_NEAR(b.front().magnitude_dB, 20.0 * std::log10(p.static_gain()), 1e-6);
  for (std::size_t i = 1; i < b.size(); ++i) {
    EXPECT_LE(b[i].phase_deg, b[i - 1].phase_deg + 1e-9);
    EXPECT_LT(b[i - 1].phase_deg - b[i].phase_deg, 30.0);
  }
}

// ----------------------------------------------------------------------------- wire moduli

TEST(LinearModels, WireModuliSmallStrainAndExactTangent) {
  // Small strain: k_e = pi_e A / l_ref, k_theta = pi_theta A (3.3 with 2.38 at e = 0, f = 0).
  const double A = 0.06e-6, l = 0.1785;
  const WireModuli s = wire_moduli(2.9e9, 6.5e6, A, l);
  EXPECT_DOUBLE_EQ(s.k_e_N_per_m, 2.9e9 * A / l);
  EXPECT_DOUBLE_EQ(s.k_theta_N_per_K, 6.5e6 * A);
  // The exact 2.38 at e = 0, f = 0 is the same.
  const WireModuli z = wire_moduli(2.9e9, 6.5e6, A, l, WireOperatingPoint{0.0, 0.0});
  EXPECT_NEAR(z.k_e_N_per_m, s.k_e_N_per_m, 1e-12 * s.k_e_N_per_m);
  // At the mass rig's rest state (e = 4.5 %, f = M g = 16.0 N, §3.2.2): F_e = f / lambda^2 +
  // pi_e lambda A, de/dq = lambda / l_ref, F_theta = pi_theta lambda A (closed form).
  const double e = 0.045, f = 1.63 * 9.81, lam = std::sqrt(1.0 + 2.0 * e);
  const WireModuli x = wire_moduli(16.4e9, 1.5e6, A, l, WireOperatingPoint{e, f});
  EXPECT_NEAR(x.k_e_N_per_m, (f / (lam * lam) + 16.4e9 * lam * A) * lam / l, 1e-9);
  EXPECT_NEAR(x.k_theta_N_per_K, 1.5e6 * lam * A, 1e-15);
  std::printf(
      "[ mass ] exact tangent at e = 4.5 %%: elastic k_e %.1f N/m (small strain %.1f), "
      "resonance %.2f rad/s (thesis 61)\n",
      x.k_e_N_per_m, 16.4e9 * A / l, std::sqrt(x.k_e_N_per_m / 1.63));
  EXPECT_THROW(wire_moduli(2.9e9, 6.5e6, 0.0, l), std::invalid_argument);
}

// ----------------------------------------------------------------------------- tuning properties

/// The thesis's computation: a built-in rig with the Table 3.2 moduli.
std::vector<LinearChannel> thesis_channels(const md::Rig& rig, bool tau_in_inertia = false) {
  LinearModelOptions o;
  o.moduli = thesis_table_3_2_moduli();
  o.thesis_tau_in_inertia = tau_in_inertia;
  return linearised_channels(rig, o);
}

TEST(TuningProperties, GainMarginAtTheComputedGainIsTheTarget) {
  // For every rig channel and both models: at kp_for_gain_margin the gain margin is the target
  // (1e-6 relative, the brief's), and, since tau_i = tau cancels the thermal pole, the phase
  // crossover is the undamped resonance sqrt(k / M) with GM = tau b k / (M K_p g) in closed
  // form (tolerance 1e-9).
  for (const std::string name : {"mass", "bias-spring", "differential", "finger"}) {
    for (const bool tau_in : {false, true}) {
      if (tau_in && name != "finger") continue;
      for (const LinearChannel& c : thesis_channels(md::resolve_rig(name), tau_in)) {
        for (const LinearPlant* p : {&c.elastic, &c.transformation}) {
          for (const double target : {2.5, 1.0, 6.0}) {
            const double kp = kp_for_gain_margin(*p, p->tau_s, target);
            const LoopMargins m =
                loop_margins(pi_controller({kp, p->tau_s}) * p->transfer_function());
            EXPECT_NEAR(m.gain_margin, target, 1e-6 * target) << name << " " << c.name;
            EXPECT_NEAR(m.phase_crossover_rad_per_s, p->resonance_rad_per_s(),
                        1e-9 * p->resonance_rad_per_s())
                << name << " " << c.name;
            const double kp_closed =
                p->tau_s * p->damping * p->stiffness / (p->inertia * p->gain * target);
            EXPECT_NEAR(kp, kp_closed, 1e-9 * kp_closed) << name << " " << c.name;
          }
        }
      }
    }
  }
}

TEST(TuningProperties, ChosenGainIsTheSmallerAndStableOnBothModels) {
  for (const std::string name : {"mass", "bias-spring", "differential", "finger"}) {
    for (const LinearChannel& c : thesis_channels(md::resolve_rig(name))) {
      const ChannelTuning t = tune_gain_margin(c, 2.5);
      EXPECT_EQ(t.chosen.kp, std::min(t.elastic.kp_at_target, t.transformation.kp_at_target));
      EXPECT_EQ(t.chosen.kp, t.transformation.kp_at_target) << name << ": §3.2.1";
      EXPECT_EQ(t.chosen.ti_s, c.transformation.tau_s);
      EXPECT_NEAR(t.transformation.chosen.margins.gain_margin, 2.5, 2.5e-6);
      EXPECT_GE(t.elastic.chosen.margins.gain_margin, 2.5);
      EXPECT_GT(t.transformation.own.margins.phase_margin_deg, 0.0);
    }
  }
}

TEST(TuningProperties, BeamAndFrameAreRefused) {
  // §5.6: no theoretical gains for the beam (its thermal behaviour is not first order).
  for (const std::string name : {"beam", "frame"}) {
    try {
      linearised_channels(md::resolve_rig(name));
      ADD_FAILURE() << name << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("§5.6"), std::string::npos) << e.what();
    }
  }
}

TEST(TuningProperties, MaterialMethodGivesTheDefaultMaterialsExtremes) {
  // Without given moduli the Table 3.2 method runs on the rig's material (20-100 C).
  const md::Rig rig = md::resolve_rig("mass");
  const LinearModuli m = moduli_from_material(rig.material);
  const md::ModuliExtremes x = md::moduli_extremes(rig.material, 20.0, 100.0);
  EXPECT_EQ(m.pi_e_elastic_Pa, x.pi_e_elastic_max_Pa);
  EXPECT_EQ(m.pi_theta_transformation_Pa_per_K, x.pi_theta_transformation_max_Pa_per_K);
  const std::vector<LinearChannel> c = linearised_channels(rig);
  EXPECT_DOUBLE_EQ(c[0].transformation.stiffness,
                   x.pi_e_transformation_min_Pa * rig.wire.area_m2 / rig.wire.l_ref_m);
  const ChannelTuning t = tune_gain_margin(c[0]);
  std::printf(
      "[ mass, material %s ] moduli %.3g / %.3g GPa, %.3g / %.3g MPa/K: Kp %.4g (tr) / "
      "%.4g (el) A^2/m\n",
      rig.material.name.c_str(), m.pi_e_elastic_Pa / 1e9, m.pi_e_transformation_Pa / 1e9,
      m.pi_theta_elastic_Pa_per_K / 1e6, m.pi_theta_transformation_Pa_per_K / 1e6,
      t.transformation.kp_at_target, t.elastic.kp_at_target);
}

// ----------------------------------------------------------------------------- thesis numbers

struct Expect {
  const char* what;
  double thesis, found;
};

/// Prints every comparison, then checks each within `tol` relative.
void check(const char* rig, const std::vector<Expect>& rows, double tol = 0.10) {
  for (const Expect& r : rows) {
    std::printf("[ %s ] %-46s thesis %9.4g  found %9.4g  (%+.1f %%)\n", rig, r.what, r.thesis,
                r.found, 100.0 * (r.found / r.thesis - 1.0));
  }
  for (const Expect& r : rows) {
    EXPECT_LE(rel(r.found, r.thesis), tol)
        << rig << ": " << r.what << ": thesis " << r.thesis << ", found " << r.found;
  }
}

TEST(LinearThesis, MassRigReproducesSection3_2_1) {
  // §3.2.1, Table 3.3 (l_ref 178.5 mm, A 0.06 mm^2, M 1.63 kg, b 7, tau 4, c 250) with the
  // Table 3.2 moduli, small-strain k_e = pi_e A / l_ref: K_p 72 (tr) / 1800 (el) A^2/m;
  // bandwidths at K_p = 72: 1.8 (tr), 0.07 rad/s (el); "applying 1800 yields 1.8 rad/s"
  // (el at its own gain); resonances 61 (el) / 25 (tr) rad/s. Tolerance 10 % (the brief's).
  // Found within 2-7 %: the small-strain k_e lies 5 % below the exact 2.38 tangent at the
  // 4.5 % rest strain (which gives 61.2 rad/s, WireModuliSmallStrainAndExactTangent).
  const ChannelTuning t = tune_gain_margin(thesis_channels(md::resolve_rig("mass"))[0], 2.5);
  check("mass",
        {{"Kp transformation (A^2/m)", 72, t.transformation.kp_at_target},
         {"Kp elastic (A^2/m)", 1800, t.elastic.kp_at_target},
         {"bandwidth tr at Kp tr (rad/s)", 1.8, t.transformation.chosen.bandwidth_rad_per_s},
         {"bandwidth el at Kp tr (rad/s)", 0.07, t.elastic.chosen.bandwidth_rad_per_s},
         {"bandwidth el at Kp el (rad/s)", 1.8, t.elastic.own.bandwidth_rad_per_s},
         {"resonance el (rad/s)", 61, t.elastic.plant.resonance_rad_per_s()},
         {"resonance tr (rad/s)", 25, t.transformation.plant.resonance_rad_per_s()}});
}

TEST(LinearThesis, BiasSpringRigReproducesSection3_3_1) {
  // §3.3.1, Table 3.4 (l_ref 209 mm, M 0.080 kg, b 10, k_s 3650 N/m; tau, c as Table 3.3):
  // K_p 9400 A^2/m, bandwidths at it 60.3 (tr) / 5.8 (el) rad/s, resonances 332 (el) / 232 (tr)
  // rad/s. Tolerance 10 %. Both the spring used (3650 N/m, the rig file) and the design value
  // (3800 N/m, §3.3) reproduce; 3800 is closer on K_p (+1 % vs -2 %) and the elastic resonance,
  // 3650 on the transformation resonance and the elastic bandwidth.
  for (const double ks : {3650.0, 3800.0}) {
    md::Rig rig = md::resolve_rig("bias-spring");
    rig.spring->stiffness_N_per_m = ks;
    const ChannelTuning t = tune_gain_margin(thesis_channels(rig)[0], 2.5);
    const std::string label = "bias spring k_s " + std::to_string(static_cast<int>(ks));
    check(label.c_str(),
          {{"Kp transformation (A^2/m)", 9400, t.chosen.kp},
           {"bandwidth tr at Kp (rad/s)", 60.3, t.transformation.chosen.bandwidth_rad_per_s},
           {"bandwidth el at Kp (rad/s)", 5.8, t.elastic.chosen.bandwidth_rad_per_s},
           {"resonance el (rad/s)", 332, t.elastic.plant.resonance_rad_per_s()},
           {"resonance tr (rad/s)", 232, t.transformation.plant.resonance_rad_per_s()}});
  }
}

TEST(LinearThesis, DifferentialRigReproducesSection3_4_2) {
  // §3.4.2, eq. 3.22 with k = k_e,a + k_e,p (both wires in the same regime), Table 3.5:
  // K_p 3400 A^2/m, bandwidths 140 (tr) / 2.0 (el) rad/s. The wire length and mass are not in
  // Table 3.5; the rig file's 209 mm and 0.080 kg (the bias-spring rig's) reproduce. Tol. 10 %.
  const ChannelTuning t = tune_gain_margin(thesis_channels(md::resolve_rig("differential"))[0]);
  check("differential",
        {{"Kp transformation (A^2/m)", 3400, t.chosen.kp},
         {"bandwidth tr at Kp (rad/s)", 140, t.transformation.chosen.bandwidth_rad_per_s},
         {"bandwidth el at Kp (rad/s)", 2.0, t.elastic.chosen.bandwidth_rad_per_s}});
  std::printf("[ differential ] resonances %.4g (el) / %.4g (tr) rad/s (not in the thesis)\n",
              t.elastic.plant.resonance_rad_per_s(), t.transformation.plant.resonance_rad_per_s());
}

TEST(LinearThesis, ExperimentalGainsGiveTheSection3_5Bandwidths) {
  // §3.5: "The theoretical closed loop bandwidth corresponding to these [used] parameter
  // values is 2.1 rad/s for the bias spring actuator, and 1.8 rad/s for the differential"
  // (Table 3.4: K_p 2000, tau_i 1.0; Table 3.5: K_p 3000, tau_i 3.8). The thesis does not say
  // which model; the elastic one reproduces both (the transformation loops give 12 and 130
  // rad/s), so it is the one asserted, within 10 %.
  const struct {
    const char* rig;
    md::PiGains used;
    double thesis;
  } cases[] = {{"bias-spring", {2000, 1.0}, 2.1}, {"differential", {3000, 3.8}, 1.8}};
  for (const auto& c : cases) {
    const LinearChannel ch = thesis_channels(md::resolve_rig(c.rig))[0];
    const LoopAnalysis el = analyse_loop(ch.elastic, c.used);
    const LoopAnalysis tr = analyse_loop(ch.transformation, c.used);
    std::printf(
        "[ %s ] used Kp %.4g, ti %.3g s: bandwidth el %.4g, tr %.4g rad/s (thesis %.3g); "
        "gain margin el %.3g, tr %.3g\n",
        c.rig, c.used.kp, c.used.ti_s, el.bandwidth_rad_per_s, tr.bandwidth_rad_per_s, c.thesis,
        el.margins.gain_margin, tr.margins.gain_margin);
    EXPECT_GT(tr.bandwidth_rad_per_s, el.bandwidth_rad_per_s);
    check(c.rig, {{"bandwidth el at the used gains (rad/s)", c.thesis, el.bandwidth_rad_per_s}});
  }
}

// The finger (§4.5.2, eq. 4.11, Table 4.8). The rig file (Table 4.7, R = 3 mm, l_m = 209 mm as
// an assumption, damping from the ratios 0.08 / 0.09 at the elastic joint stiffness) does not
// reproduce Table 4.8 with either reading of 4.11, so the comparison is DISABLED; the reasons
// (docs/tuning.md, "Finger"):
//  - the joints' resonance ratio is sqrt(M11 / M22) = 2.97 for any stiffness and either reading
//    (tau multiplies both inertias), while the thesis's 13.5 / 3.9 = 3.46 needs M11 / M22 = 12.0
//    with identical wires; Table 4.7 gives 8.83 (FingerJointRatioIsFixedByTable4_7);
//  - solving the thesis's own numbers (resonance, K_p, transformation bandwidth per joint) for
//    M', b, k of 4.11 gives k = 0.0152 N m/rad for both joints (l_m = 206 mm with both wires,
//    close to the 209 mm wire of chapter 3, not 60 mm), elastic damping ratios 0.091 / 0.094
//    (measured 0.08 / 0.09) and the elastic bandwidths 0.0275 / 0.099 (printed 0.028 / 0.1),
//    but inertias 1.83 M11 and 1.34 M22: neither M_ii (1x) nor M_ii tau (4x).
//  - M_ii s^2 with the rig's l_m = 209 mm: K_p 0.163 / 0.546 (+16 / +9 %), resonances 5.2 /
//    15.6 rad/s (+34 / +16 %): the closest match, off by the inertia of the previous point;
//    with l_m = 60 mm: K_p 1.06 / 3.55, resonances 9.8 / 29 rad/s (7x, 2.5x off);
//    M_ii tau s^2: K_p 0.27 / 0.89, resonances 4.9 / 14.5 rad/s (closer, still 1.8-1.9x on K_p);
//    with l_m = 90 mm that reading fits K_p and joint 1's resonance, but the bandwidths come out
//    2.5x low: below resonance bandwidth ~ K_p c k_theta R / (tau K_tr) whatever the inertia
//    term, so the thesis's K_p / bandwidth pairs need K_tr of l_m ~ 206 mm.
TEST(LinearThesis, DISABLED_FingerRigReproducesTable4_8) {
  for (const bool tau_in : {false, true}) {
    const std::vector<LinearChannel> ch = thesis_channels(md::resolve_rig("finger"), tau_in);
    const ChannelTuning j1 = tune_gain_margin(ch[0]), j2 = tune_gain_margin(ch[1]);
    check(tau_in ? "finger, M_ii tau" : "finger, M_ii",
          {{"joint 1 Kp (A^2/rad)", 0.14, j1.chosen.kp},
           {"joint 2 Kp (A^2/rad)", 0.5, j2.chosen.kp},
           {"joint 1 resonance tr (rad/s)", 3.9, j1.transformation.plant.resonance_rad_per_s()},
           {"joint 2 resonance tr (rad/s)", 13.5, j2.transformation.plant.resonance_rad_per_s()},
           {"joint 1 bandwidth tr (rad/s)", 0.76, j1.transformation.chosen.bandwidth_rad_per_s},
           {"joint 1 bandwidth el (rad/s)", 0.028, j1.elastic.chosen.bandwidth_rad_per_s},
           {"joint 2 bandwidth tr (rad/s)", 2.76, j2.transformation.chosen.bandwidth_rad_per_s},
           {"joint 2 bandwidth el (rad/s)", 0.1, j2.elastic.chosen.bandwidth_rad_per_s}});
  }
}

TEST(LinearThesis, FingerJointRatioIsFixedByTable4_7) {
  // Why the finger cannot be reproduced by choosing l_m or the reading of 4.11 (see above).
  // Closed-form properties, tolerance 1e-12: the resonance ratio of the joints is
  // sqrt(M11 / M22) whatever the stiffness; M_ii tau s^2 divides the resonances by sqrt(tau)
  // and the gain-margin K_p by tau (b_i unchanged). The printed comparison table is the
  // evidence for docs/tuning.md.
  const md::Rig rig = md::resolve_rig("finger");
  const std::vector<LinearChannel> phys = thesis_channels(rig, false);
  const std::vector<LinearChannel> thes = thesis_channels(rig, true);
  const double ratio =
      phys[1].transformation.resonance_rad_per_s() / phys[0].transformation.resonance_rad_per_s();
  EXPECT_NEAR(ratio, std::sqrt(phys[0].transformation.inertia / phys[1].transformation.inertia),
              1e-12 * ratio);
  EXPECT_GT(rel(ratio, 13.5 / 3.9), 0.10) << "the thesis's joint ratio would be reproducible";
  const double tau = rig.wire.tau_s;
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(thes[j].transformation.resonance_rad_per_s(),
                phys[j].transformation.resonance_rad_per_s() / std::sqrt(tau), 1e-12);
    const ChannelTuning a = tune_gain_margin(phys[j]), b = tune_gain_margin(thes[j]);
    EXPECT_NEAR(b.chosen.kp, a.chosen.kp / tau, 1e-9 * a.chosen.kp);
  }
  std::printf(
      "[ finger ] M11 %.4g, M22 %.4g kg m^2 (App. A at phi_m); joint resonance ratio "
      "%.3f (thesis 13.5/3.9 = %.3f)\n",
      phys[0].transformation.inertia, phys[1].transformation.inertia, ratio, 13.5 / 3.9);
  // the alternatives, printed: the rig file (l_m 209 mm, the chapter-3 wire) with either
  // reading, 60 mm, and 90 mm (which fits K_p with the M_ii tau reading)
  md::Rig short_wire = rig, mid_wire = rig;
  short_wire.finger->wire_length_m = 0.060;
  mid_wire.finger->wire_length_m = 0.090;
  const struct {
    const char* label;
    std::vector<LinearChannel> ch;
  } variants[] = {{"l_m 209 mm, M_ii", phys},
                  {"l_m 209 mm, M_ii tau", thes},
                  {"l_m 60 mm, M_ii", thesis_channels(short_wire, false)},
                  {"l_m 60 mm, M_ii tau", thesis_channels(short_wire, true)},
                  {"l_m 90 mm, M_ii tau", thesis_channels(mid_wire, true)}};
  std::printf("[ finger ] %-22s %8s %8s %8s %8s %8s %8s %8s %8s\n", "variant", "Kp1", "Kp2",
              "w_tr1", "w_tr2", "bw_tr1", "bw_el1", "bw_tr2", "bw_el2");
  std::printf("[ finger ] %-22s %8.3g %8.3g %8.3g %8.3g %8.3g %8.3g %8.3g %8.3g\n", "thesis", 0.14,
              0.5, 3.9, 13.5, 0.76, 0.028, 2.76, 0.1);
  for (const auto& v : variants) {
    const ChannelTuning j1 = tune_gain_margin(v.ch[0]), j2 = tune_gain_margin(v.ch[1]);
    std::printf("[ finger ] %-22s %8.3g %8.3g %8.3g %8.3g %8.3g %8.3g %8.3g %8.3g\n", v.label,
                j1.chosen.kp, j2.chosen.kp, j1.transformation.plant.resonance_rad_per_s(),
                j2.transformation.plant.resonance_rad_per_s(),
                j1.transformation.chosen.bandwidth_rad_per_s, j1.elastic.chosen.bandwidth_rad_per_s,
                j2.transformation.chosen.bandwidth_rad_per_s,
                j2.elastic.chosen.bandwidth_rad_per_s);
  }
}

TEST(LinearThesis, RigFilesCarryTheGainMarginGainsOfTheirOwnMaterial) {
  // The rig files' pi: sections are the thesis's tuning procedure (gain margin 2.5 on the
  // transformation model, ti = tau, §3.2.1) applied to the simulated wire (the rig's material),
  // not the gains the thesis used on its hardware: those (e.g. 800 A^2/m on the mass rig,
  // 11x its calculated 72) limit-cycle on a plant whose transformation modulus is the model's
  // worst case (docs/tracking.md). Rounded to 4 digits in the files.
  for (const char* name : {"mass", "bias-spring", "differential", "finger"}) {
    const md::Rig rig = md::resolve_rig(name);
    const std::vector<LinearChannel> ch = linearised_channels(rig);
    ASSERT_EQ(ch.size(), rig.pi.size()) << name;
    for (std::size_t c = 0; c < ch.size(); ++c) {
      const ChannelTuning t = tune_gain_margin(ch[c]);
      EXPECT_NEAR(rig.pi[c].kp, t.chosen.kp, 5e-4 * t.chosen.kp) << name << " channel " << c;
      EXPECT_EQ(rig.pi[c].ti_s, t.chosen.ti_s) << name << " channel " << c;
    }
  }
}

}  // namespace
}  // namespace smactl::optimizer
