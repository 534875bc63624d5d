// The calendar queue against a reference ordered set of (key, particle): the same next event
// after every operation, through ties, removals (keys at or beyond the limit), keys earlier
// than the current day (round-off contacts predicted from an older clock), and long gaps that
// make the queue turn over all its buckets.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "kickgas/calendar_queue.hpp"

using namespace kickgas;

namespace {

struct Reference {
  std::set<std::pair<double, int>> entries;
  std::vector<double> key;
  explicit Reference(int n) : key(n, -1.0) {}
  void update(int i, double k, double limit) {
    if (key[i] >= 0.0) entries.erase({key[i], i});
    key[i] = -1.0;
    if (k < limit) {
      key[i] = k;
      entries.insert({k, i});
    }
  }
};

}  // namespace

TEST(CalendarQueue, PopsInTheOrderOfKeyThenIndex) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 300;
  const double limit = 50.0;
  for (int round = 0; round < 3; ++round) {
    CalendarQueue q;
    q.reset(n);
    Reference ref(n);
    std::vector<double> start(n);
    for (int i = 0; i < n; ++i) start[i] = i % 7 == 0 ? 2.5 : 3.0 * u(rng);  // ties on purpose
    start[1] = 99.0;                                                         // beyond the limit
    q.rebuild(n, [&](int i) { return start[i]; }, limit);
    for (int i = 0; i < n; ++i) ref.update(i, start[i], limit);
    double now = 0.0;
    for (int step = 0; step < 20000 && !ref.entries.empty(); ++step) {
      ASSERT_FALSE(q.empty());
      const auto [key, id] = *ref.entries.begin();
      ASSERT_EQ(q.top(), id) << "step " << step;
      ASSERT_EQ(q.top_key(), key) << "step " << step;
      now = key;
      // The event's particle gets a later key (sometimes a long jump, sometimes none), and
      // a few others are updated too, some to "now" or just before it.
      const double r = u(rng);
      const double next = r < 0.05 ? limit + 1.0 : (r < 0.1 ? now + 20.0 * u(rng) : now + 3.0 * u(rng));
      q.update(id, next, limit);
      ref.update(id, next, limit);
      for (int extra = 0; extra < 2; ++extra) {
        const int j = static_cast<int>(u(rng) * n);
        const double s = u(rng);
        const double k = s < 0.1 ? now : (s < 0.15 ? std::max(0.0, now - 1e-3) : now + 3.0 * u(rng));
        q.update(j, k, limit);
        ref.update(j, k, limit);
      }
    }
    EXPECT_EQ(q.empty(), ref.entries.empty());
  }
}

TEST(CalendarQueue, EmptyAndAllKeysZero) {
  CalendarQueue q;
  q.reset(4);
  q.rebuild(4, [](int) { return 10.0; }, 1.0);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.top_key(), std::numeric_limits<double>::infinity());
  q.rebuild(4, [](int) { return 0.0; }, 1.0);
  EXPECT_EQ(q.top(), 0);
  q.update(0, 5.0, 1.0);
  EXPECT_EQ(q.top(), 1);
  EXPECT_EQ(q.top_key(), 0.0);
}
