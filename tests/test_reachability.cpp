// What a rig can follow (models/reachability.hpp): the mass rig's range between rest (cold, the
// 1.63 kg mass stretching the martensitic wire) and the hottest state the limits allow, and the
// speed free cooling gives back toward rest; references that leave the range or outrun cooling.
#include <smactl/models/reachability.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace {

namespace md = smactl::models;

std::vector<double> times(int n, double dt) {
  std::vector<double> t(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) t[static_cast<std::size_t>(k)] = k * dt;
  return t;
}

TEST(Reachability, MassRigRangeIsRestDownToTheHottestState) {
  const md::RigReach r = md::rig_reach(md::resolve_rig("mass"));
  ASSERT_TRUE(r.computed);
  ASSERT_EQ(r.outputs.size(), 1u);
  const md::OutputReach& q = r.outputs[0];
  EXPECT_EQ(q.column, "q_mm");
  std::printf("[ reach ] mass q_mm rest %.4f, hot %.4f (%s)\n", q.rest, q.hot, q.hot_state.c_str());
  EXPECT_NEAR(q.rest, 8.09, 0.02);  // tests/test_cli_trajectory.cpp: the rest state
  EXPECT_LT(q.hot, q.rest - 2.0);   // heating lifts the mass by millimetres (§3.2.2)
  EXPECT_EQ(q.hi, q.rest);
  EXPECT_EQ(q.lo, q.hot);
  // 2.39 steady: 22 C + 250 K/A^2 I^2 = 100 C at I = 0.5586 A, below I_max 1 A
  EXPECT_NE(q.hot_state.find("100 C (0.5586 A)"), std::string::npos) << q.hot_state;
  ASSERT_FALSE(q.cooling_speed.empty());
  double v_max = 0;
  for (double v : q.cooling_speed) v_max = std::max(v_max, v);
  EXPECT_GT(v_max, 0.0);
}

TEST(Reachability, AWaveAroundRestAndAFastReturnAreNamedWithTheirSpans) {
  const md::RigReach r = md::rig_reach(md::resolve_rig("mass"));
  const md::OutputReach& q = r.outputs[0];
  const double dt = 0.05;
  const std::vector<double> t = times(401, dt);
  // the sinusoid of `smactl trajectory --rig mass` before the fix: 1.5 mm around the rest state
  std::vector<double> around_rest(t.size()), inside(t.size()), fast(t.size());
  const double mid = 0.5 * (q.lo + q.hi);
  for (std::size_t k = 0; k < t.size(); ++k) {
    around_rest[k] = q.rest + 1.5 * std::sin(2 * M_PI * t[k] / 10);
    inside[k] = mid + 0.25 * (q.hi - q.lo) * std::sin(2 * M_PI * t[k] / 20);
    // from the hot end back to rest in 1 s: far faster than free cooling (tau 4 s)
    fast[k] = t[k] < 5 ? q.lo : t[k] < 6 ? q.lo + (q.hi - q.lo) * (t[k] - 5) : q.hi;
  }
  const auto spans = md::unreachable_spans(r, t, {around_rest});
  ASSERT_FALSE(spans.empty());
  const md::UnreachableSpan& s = spans.front();
  EXPECT_EQ(s.kind, md::UnreachableSpan::past_rest);
  EXPECT_NEAR(s.worst, 1.5, 1e-6);  // the crest is 1.5 mm past rest
  EXPECT_NEAR(s.limit, q.rest, 1e-12);
  EXPECT_GT(s.from_s, 0.0);
  EXPECT_LT(s.to_s, 5.0);  // the first half period
  EXPECT_NE(s.text().find("beyond the rest state (cold, no current)"), std::string::npos)
      << s.text();
  // the troughs (8.09 - 1.5 mm) are inside the range: no past_hot span
  for (const auto& x : spans) EXPECT_NE(x.kind, md::UnreachableSpan::past_hot) << x.text();

  EXPECT_TRUE(md::unreachable_spans(r, t, {inside}).empty());

  const auto f = md::unreachable_spans(r, t, {fast});
  bool too_fast = false;
  for (const auto& x : f) {
    if (x.kind != md::UnreachableSpan::faster_than_cooling) continue;
    too_fast = true;
    EXPECT_GE(x.from_s, 4.95);
    EXPECT_LE(x.to_s, 6.05);
    EXPECT_GT(x.worst, 1.5 * x.limit) << x.text();
  }
  EXPECT_TRUE(too_fast);
}

TEST(Reachability, EmbeddedWireRigsSayTheyAreNotChecked) {
  const md::RigReach r = md::rig_reach(md::resolve_rig("beam"));
  EXPECT_FALSE(r.computed);
  EXPECT_NE(r.note.find("not computed"), std::string::npos);
  EXPECT_TRUE(md::unreachable_spans(r, times(10, 0.05), {std::vector<double>(10, 99.0)}).empty());
}

}  // namespace
