// The event queues against a reference ordered set of (key, rank, particle): the same next
// event after every operation, through ties (equal keys, ordered by rank), removals (keys at or
// beyond the limit), zero keys, keys earlier than the current one (round-off contacts predicted
// from an older clock), long gaps (the flat calendar turns over all its buckets, the ladder
// starts its coarse level again from the far run), keys so large that their days are capped,
// and both rebuilds. Every queue class is tested: the flat calendar, the ladder and the
// CalendarQueue that picks one of them by size.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "kickgas/calendar_queue.hpp"

using namespace kickgas;

namespace {

struct Reference {
  std::set<std::tuple<double, int, int>> entries;  // (key, rank, particle)
  std::vector<double> key;
  std::vector<char> queued;
  std::vector<int> rank;
  explicit Reference(std::vector<int> ranks)
      : key(ranks.size(), 0.0), queued(ranks.size(), 0), rank(std::move(ranks)) {}
  void update(int i, double k, double limit) {
    if (queued[i]) entries.erase({key[i], rank[i], i});
    queued[i] = k < limit;
    key[i] = k;
    if (queued[i]) entries.insert({k, rank[i], i});
  }
  void clear() {
    entries.clear();
    std::fill(queued.begin(), queued.end(), 0);
  }
};

template <class Q>
class EventQueue : public ::testing::Test {};
using Queues = ::testing::Types<FlatCalendarQueue, LadderQueue, CalendarQueue>;
TYPED_TEST_SUITE(EventQueue, Queues);

// Checks that q and ref agree on the next event, or both are empty.
template <class Q>
::testing::AssertionResult same_top(Q& q, const Reference& ref) {
  if (q.empty() != ref.entries.empty()) return ::testing::AssertionFailure() << "empty() differs";
  if (ref.entries.empty()) {
    if (q.top_key() != std::numeric_limits<double>::infinity()) return ::testing::AssertionFailure() << "top_key of an empty queue";
    return ::testing::AssertionSuccess();
  }
  const auto& [key, rank, id] = *ref.entries.begin();
  if (q.top() != id || q.top_key() != key)
    return ::testing::AssertionFailure() << "top " << q.top() << " key " << q.top_key() << ", reference " << id << " key " << key;
  return ::testing::AssertionSuccess();
}

// A random shuffle of 0..n-1 (the ranks: ties do not go to the lower index).
std::vector<int> shuffled(int n, std::mt19937_64& rng) {
  std::vector<int> r(n);
  std::iota(r.begin(), r.end(), 0);
  std::shuffle(r.begin(), r.end(), rng);
  return r;
}

// Pops `steps` events as the engine does (the event's particle always gets a new key) and
// updates a few other particles after each, with keys chosen to hit every path: ties with the
// current key and with others' keys (on a grid of 1/64), zero, just before now, exactly at the
// limit, beyond it, and long jumps.
template <class Q>
void run_against_reference(Q& q, Reference& ref, std::mt19937_64& rng, double limit, double spread, int steps) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = static_cast<int>(ref.key.size());
  const auto fresh = [&](double now) {
    const double r = u(rng);
    if (r < 0.05) return limit;                                     // at the limit: out
    if (r < 0.08) return limit + spread * u(rng);                   // beyond it
    if (r < 0.13) return now;                                       // a tie with the current key
    if (r < 0.16) return std::max(0.0, now - 1e-3 * u(rng));        // before it
    if (r < 0.18) return 0.0;
    if (r < 0.30) return std::floor((now + spread * u(rng)) * 64.0) / 64.0;  // on a grid: ties
    if (r < 0.35) return std::min(limit, now + 20.0 * spread * u(rng));      // a long jump
    return now + spread * u(rng);
  };
  for (int step = 0; step < steps && !ref.entries.empty(); ++step) {
    ASSERT_TRUE(same_top(q, ref)) << "step " << step;
    const auto [now, rank, id] = *ref.entries.begin();
    const double next = fresh(now);
    q.update(id, next, limit);
    ref.update(id, next, limit);
    const int extra = static_cast<int>(u(rng) * 3.0);
    for (int e = 0; e < extra; ++e) {
      const int j = static_cast<int>(u(rng) * n);
      const double k = fresh(now);
      q.update(j, k, limit);
      ref.update(j, k, limit);
    }
  }
  ASSERT_TRUE(same_top(q, ref));
}

}  // namespace

TYPED_TEST(EventQueue, PopsInTheOrderOfKeyThenRank) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const int n : {1, 2, 17, 300, 5000}) {
    for (int round = 0; round < 3; ++round) {
      TypeParam q;
      q.reset(n);
      Reference ref(round == 0 ? [&] { std::vector<int> r(n); std::iota(r.begin(), r.end(), 0); return r; }()
                               : shuffled(n, rng));
      const double limit = 50.0;
      std::vector<double> start(n);
      for (int i = 0; i < n; ++i) start[i] = i % 7 == 0 ? 2.5 : (i % 11 == 0 ? 0.0 : 3.0 * u(rng));  // ties on purpose
      if (n > 1) start[1] = 99.0;  // beyond the limit
      if (n > 3) start[3] = limit;  // at it
      q.rebuild(n, [&](int i) { return start[i]; }, limit, round == 0 ? nullptr : ref.rank.data());
      for (int i = 0; i < n; ++i) ref.update(i, start[i], limit);
      run_against_reference(q, ref, rng, limit, 3.0, 40000);
      // Rebuilt in the middle of a window (entries still queued): the old ones are all gone.
      for (int i = 0; i < n; ++i) start[i] = 1.0 + 2.0 * u(rng);
      q.rebuild(n, [&](int i) { return start[i]; }, limit, round == 0 ? nullptr : ref.rank.data());
      ref.clear();
      for (int i = 0; i < n; ++i) ref.update(i, start[i], limit);
      run_against_reference(q, ref, rng, limit, 1.0, 20000);
      // Drained, then filled again by updates alone.
      while (!ref.entries.empty()) {
        const int id = std::get<2>(*ref.entries.begin());
        ASSERT_TRUE(same_top(q, ref));
        q.update(id, limit, limit);
        ref.update(id, limit, limit);
      }
      ASSERT_TRUE(same_top(q, ref));
      for (int i = 0; i < n; i += 3) {
        const double k = 10.0 + u(rng);
        q.update(i, k, limit);
        ref.update(i, k, limit);
      }
      run_against_reference(q, ref, rng, limit, 2.0, 10000);
    }
  }
}

// The window path of the engine: only listed particles (some listed twice, some outside the
// window) go into an empty queue.
TYPED_TEST(EventQueue, RebuildListed) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 4000;
  const double limit = 5.0;
  TypeParam q;
  q.reset(n);
  Reference ref(shuffled(n, rng));
  std::vector<double> key(n);
  for (int round = 0; round < 6; ++round) {
    for (int i = 0; i < n; ++i) key[i] = u(rng) < 0.3 ? limit + 1.0 : std::floor(limit * u(rng) * 256.0) / 256.0;
    std::vector<int> list;
    const int count = round == 0 ? 0 : (round == 1 ? 3 : (round % 2 ? 100 : 3000));
    for (int a = 0; a < count; ++a) list.push_back(static_cast<int>(u(rng) * n));
    for (int a = 0; a < count / 10; ++a) list.push_back(list[static_cast<std::size_t>(a)]);  // listed twice
    ASSERT_TRUE(q.empty());
    q.rebuild_listed(list.data(), static_cast<int>(list.size()), [&](int i) { return key[i]; }, limit, ref.rank.data());
    for (const int i : list) ref.update(i, key[i], limit);
    ASSERT_TRUE(same_top(q, ref));
    run_against_reference(q, ref, rng, limit, 0.5, 20000);
    // Empty it for the next round, as the end of a window does.
    while (!ref.entries.empty()) {
      const int id = std::get<2>(*ref.entries.begin());
      q.update(id, limit, limit);
      ref.update(id, limit, limit);
      ASSERT_TRUE(same_top(q, ref));
    }
  }
}

// Keys many bucket widths apart (long gaps), up to days beyond the caps (2^30 fine days in the
// flat calendar, 2^50 in the ladder): the order is still by key, then rank.
TYPED_TEST(EventQueue, LongGapsAndCappedDays) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 3000;
  const double limit = std::numeric_limits<double>::infinity();
  TypeParam q;
  q.reset(n);
  Reference ref(shuffled(n, rng));
  // The widths are set by the first keys, all within 1e-6: width about 1e-9.
  std::vector<double> start(n);
  for (int i = 0; i < n; ++i) start[i] = 1e-6 * u(rng);
  q.rebuild(n, [&](int i) { return start[i]; }, limit, ref.rank.data());
  for (int i = 0; i < n; ++i) ref.update(i, start[i], limit);
  for (int step = 0; step < 30000 && !ref.entries.empty(); ++step) {
    ASSERT_TRUE(same_top(q, ref)) << "step " << step;
    const auto [now, rank, id] = *ref.entries.begin();
    const double r = u(rng);
    // Gaps of 1e-9 to 1e12 (days up to 1e21: capped); every tenth key ties with a capped one.
    double next = now + std::pow(10.0, -9.0 + 21.0 * u(rng));
    if (r < 0.1) next = 1e12;
    if (r > 0.999) next = limit;  // out
    q.update(id, next, limit);
    ref.update(id, next, limit);
  }
  ASSERT_TRUE(same_top(q, ref));
}

TYPED_TEST(EventQueue, EmptyAndAllKeysZero) {
  TypeParam q;
  q.reset(4);
  q.rebuild(4, [](int) { return 10.0; }, 1.0);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.top_key(), std::numeric_limits<double>::infinity());
  q.rebuild(4, [](int) { return 0.0; }, 1.0);
  EXPECT_EQ(q.top(), 0);
  q.update(0, 5.0, 1.0);
  EXPECT_EQ(q.top(), 1);
  EXPECT_EQ(q.top_key(), 0.0);
  q.update(1, 0.0, 1.0);  // the same key again: one entry, not two
  q.update(1, 0.5, 1.0);
  EXPECT_EQ(q.top(), 2);
  q.update(2, 0.5, 1.0);
  q.update(3, 0.5, 1.0);
  EXPECT_EQ(q.top(), 1);
  q.update(1, 1.0, 1.0);
  EXPECT_EQ(q.top(), 2);
  q.update(2, 1.0, 1.0);
  EXPECT_EQ(q.top(), 3);
  q.update(3, 1.0, 1.0);
  EXPECT_TRUE(q.empty());
}
