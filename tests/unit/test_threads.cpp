// The thread-count chooser (sph_engine/include/sphdem/sph/threads.hpp) fed with made-up step
// times: it must pick the faster count at start-up, move when the machine changes, and keep the
// cost of its re-checks small.
#include <gtest/gtest.h>

#include <functional>

#include "sphdem/sph/threads.hpp"

using namespace sphdem::sph;

namespace {
ThreadTunerOptions adaptive(int max) {
  ThreadTunerOptions o;
  o.max_threads = max;
  o.adaptive = true;
  return o;
}
struct Totals {
  double seconds = 0;
  double seconds_on[9] = {};
};
// Runs `steps` steps whose time per thread count comes from `cost(count, elapsed)`.
Totals drive(ThreadTuner& t, long steps, const std::function<double(int, double)>& cost) {
  Totals r;
  for (long s = 0; s < steps; ++s) {
    const int n = t.begin();
    const double dt = cost(n, r.seconds);
    t.end(dt);
    r.seconds += dt;
    r.seconds_on[n] += dt;
  }
  return r;
}
}  // namespace

TEST(ThreadTuner, FixedKeepsTheGivenCount) {
  ThreadTunerOptions o;
  o.max_threads = 4;
  ThreadTuner t(o);
  EXPECT_FALSE(t.adaptive());
  drive(t, 100, [](int n, double) { return n == 4 ? 1.0 : 1e-6; });
  EXPECT_EQ(t.begin(), 4);
  EXPECT_EQ(t.rechecks(), 0);
}

TEST(ThreadTuner, OneThreadAvailableIsNotAdaptive) {
  ThreadTuner t(adaptive(1));
  EXPECT_FALSE(t.adaptive());
  EXPECT_EQ(t.begin(), 1);
}

TEST(ThreadTuner, PicksTheFasterCountAtStartUp) {
  // An idle machine: 2 threads 1.9x faster.
  ThreadTuner a(adaptive(2));
  drive(a, 200, [](int n, double) { return n == 2 ? 1.0e-3 : 1.9e-3; });
  EXPECT_EQ(a.begin(), 2);
  ASSERT_GE(a.changes().size(), 1u);
  EXPECT_EQ(a.changes().front().to, 2);
  // A busy one: 2 threads 3x slower than 1.
  ThreadTuner b(adaptive(2));
  drive(b, 200, [](int n, double) { return n == 2 ? 3.0e-3 : 1.0e-3; });
  EXPECT_EQ(b.begin(), 1);
  EXPECT_EQ(b.changes().front().to, 1);
  // Four cores: candidates 4, 2, 1; 2 is the fastest.
  ThreadTuner c(adaptive(4));
  drive(c, 300, [](int n, double) { return n == 4 ? 2.0e-3 : n == 2 ? 1.0e-3 : 1.8e-3; });
  EXPECT_EQ(c.begin(), 2);
}

TEST(ThreadTuner, FollowsTheMachineDuringTheRun) {
  // 2 threads fast for the first 10 s of steps, then a core is taken (2 threads 4x slower),
  // then given back after 60 s.
  ThreadTuner t(adaptive(2));
  auto cost = [](int n, double now) {
    const bool busy = now > 10 && now < 60;
    if (n == 1) return 2.0e-3;
    return busy ? 8.0e-3 : 1.05e-3;
  };
  drive(t, 200000, cost);
  ASSERT_GE(t.changes().size(), 3u) << t.describe();
  EXPECT_EQ(t.changes()[0].to, 2);
  EXPECT_EQ(t.changes()[1].to, 1);
  EXPECT_EQ(t.changes()[2].to, 2);
  EXPECT_EQ(t.begin(), 2);
  EXPECT_GT(t.changes()[1].step, 0);
}

TEST(ThreadTuner, ReChecksCostLittle) {
  // 1 thread 2x faster for the whole run: the time spent on 2 threads (start-up and re-checks)
  // over 100 s of steps. Measured 0.22 % (a re-check every 2 s; a count 1.5x slower than the
  // best ends its window after two steps); tolerance 0.6 %.
  ThreadTuner t(adaptive(2));
  const Totals r = drive(t, 100000, [](int n, double) { return n == 2 ? 2.0e-3 : 1.0e-3; });
  EXPECT_GT(t.rechecks(), 2);
  EXPECT_LT(r.seconds_on[2] / r.seconds, 0.006) << t.describe();
  // And the chooser does not flip between nearly equal counts (within the 10 % margin).
  ThreadTuner u(adaptive(2));
  drive(u, 100000, [](int n, double now) { return (n == 2 ? 1.0e-3 : 1.04e-3) * (1 + 0.02 * ((long)(now * 7) % 2)); });
  EXPECT_LE(u.changes().size(), 2u) << u.describe();
}
