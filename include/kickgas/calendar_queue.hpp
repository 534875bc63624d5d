#pragma once
// The event queue: a calendar queue (Brown 1988) with one entry per particle, keyed by the
// time of the particle's next event in the current window.
//
// Time is cut into buckets of width `width`; an entry with key t lives in bucket floor(t /
// width) modulo the bucket count. The next event is the smallest (key, particle) among the
// entries of the current bucket; buckets are visited in time order. Insertion and removal are
// O(1) and branch-free (the lists are linked through one array, with a dummy entry), and the
// buckets hold about two entries each, so an update costs a few dozen instructions instead of
// the log2 N sift of a binary heap, which after every event sinks the particle's new, later key
// through every level with two unpredictable compares.
//
// The order is exactly that of a heap on (key, rank of the particle): key1 < key2 implies
// floor(key1 / width) <= floor(key2 / width), and equal keys share a bucket, where the lower
// rank wins (the engine's ranks are the particles' labels, which do not change when it
// renumbers them in memory). Trajectories do not depend on the bucket width.
#include <algorithm>
#include <bit>
#include <cassert>
#include <cstdint>
#include <limits>
#include <vector>

#include "kickgas/huge_pages.hpp"

namespace kickgas {

class CalendarQueue {
 public:
  void reset(int n) {
    n_ = n;
    entry_.assign(n + 1, Entry{});  // entry n: the dummy (see Entry)
    active_.assign(n, 0);
    link_.assign(n + 2, -1);        // n + 1 + one bucket head
    mask_ = 0;
    size_ = 0;
    today_ = 0;
    stale_min_ = true;
  }

  // Builds the queue from every particle i < n whose key(i) is below `limit` (O(n)), choosing
  // the bucket width so that the earliest entries have about two per bucket. Ties between equal
  // keys go to the lower rank[i] until the next rebuild (rank must stay valid until then;
  // null: the lower index).
  template <class Key>
  void rebuild(int n, Key&& key, double limit, const int* rank = nullptr) {
    rank_ = rank;
    // Without branches on whether a key is in the window (with short windows, a coin toss per
    // particle): the queued particles are listed in active_ as they come.
    // (The count is a local: as the member size_ it went through memory, a store-to-load
    // chain from each particle to the next.)
    double sum = 0.0;
    int queued = 0;
    for (int i = 0; i < n; ++i) {
      const double k = key(i);
      entry_[i].key = k;
      entry_[i].day = kAbsent;
      const bool in_window = k < limit;
      active_[static_cast<std::size_t>(queued)] = i;
      queued += static_cast<int>(in_window);
      sum += in_window ? k : 0.0;
    }
    size_ = queued;
    // Pending events are spread over a few mean waiting times: two entries per bucket, and
    // about four mean waiting times before the buckets wrap around.
    const double mean = size_ > 0 ? sum / size_ : 1.0;
    const auto buckets = std::bit_ceil(static_cast<std::uint32_t>(2 * size_ + 2));
    inv_width_ = size_ > 0 && mean > 0.0 ? size_ / (2.0 * mean) : 1.0;
    if (!(inv_width_ < 1e12)) inv_width_ = 1e12;  // all keys (nearly) zero
    link_.assign(static_cast<std::size_t>(n_) + 1 + buckets, -1);
    mask_ = buckets - 1;
    today_ = 0;
    size_ = 0;  // counted again by insert
    for (int a = 0; a < queued; ++a) insert(active_[static_cast<std::size_t>(a)]);
    stale_min_ = true;
  }

  // The same as rebuild, with only the particles in list[0..count) as candidates (a particle
  // may be listed more than once): every other particle stays out of the queue. For an empty
  // queue only (every entry absent), so that a window in which few particles have an event
  // costs O(count) instead of O(n). The same order as rebuild over all particles.
  template <class Key>
  void rebuild_listed(const int* list, int count, Key&& key, double limit, const int* rank = nullptr) {
    assert(size_ == 0);
    rank_ = rank;
    double sum = 0.0;
    int queued = 0;
    active_.resize(static_cast<std::size_t>(count));
    for (int a = 0; a < count; ++a) {
      const int i = list[a];
      if (entry_[i].day == kListed) continue;
      const double k = key(i);
      entry_[i].key = k;
      const bool in_window = k < limit;
      entry_[i].day = in_window ? kListed : kAbsent;
      active_[static_cast<std::size_t>(queued)] = i;
      queued += static_cast<int>(in_window);
      sum += in_window ? k : 0.0;
    }
    const double mean = queued > 0 ? sum / queued : 1.0;
    const auto buckets = std::bit_ceil(static_cast<std::uint32_t>(2 * queued + 2));
    inv_width_ = queued > 0 && mean > 0.0 ? queued / (2.0 * mean) : 1.0;
    if (!(inv_width_ < 1e12)) inv_width_ = 1e12;
    // Only the bucket heads need resetting: an entry's own link is written when it is inserted.
    link_.resize(static_cast<std::size_t>(n_) + 1 + buckets);
    std::fill(link_.begin() + n_ + 1, link_.end(), -1);
    mask_ = buckets - 1;
    today_ = 0;
    for (int a = 0; a < queued; ++a) insert(active_[static_cast<std::size_t>(a)]);
    stale_min_ = true;
  }

  // Sets particle i's key; keys at or beyond `limit` take it out of the queue.
  void update(int i, double key, double limit) {
    if (entry_[i].day != kAbsent) remove(i);
    entry_[i].key = key;
    if (key < limit) insert(i);
  }

  bool empty() const { return size_ == 0; }
  int top() {
    if (stale_min_) find_min();
    return min_;
  }
  double top_key() {
    if (stale_min_) find_min();
    return size_ == 0 ? kNone : entry_[min_].key;
  }

  std::size_t memory_bytes() const {
    return entry_.capacity() * sizeof(Entry) + (link_.capacity() + active_.capacity()) * sizeof(int);
  }

 private:
  static constexpr std::int32_t kAbsent = -1;
  static constexpr std::int32_t kListed = -2;  // rebuild_listed: seen once already
  static constexpr double kLastDay = 0x1p30;
  static constexpr double kNone = std::numeric_limits<double>::infinity();

  void insert(int i) {
    // An event is never earlier than the one being processed, except a contact predicted at
    // once (t = 0 from round-off overlap) from an older clock: it goes to today's bucket,
    // where it is the smallest key.
    // (Days are capped at 2^30 so they fit in 32 bits: the cap keeps the order, capped entries
    // share a day and are ordered by key there.)
    std::int64_t day = static_cast<std::int64_t>(std::min(entry_[i].key * inv_width_, kLastDay));
    day = day < today_ ? today_ : day;
    entry_[i].day = static_cast<std::int32_t>(day);
    const int head = head_slot(day), first = link_[head];
    link_[i] = first;
    entry_[i].prev = head;
    entry_[or_dummy(first)].prev = i;
    link_[head] = i;
    ++size_;
    stale_min_ = stale_min_ | (day == today_);
  }
  void remove(int i) {
    const int next = link_[i], prev = entry_[i].prev;
    link_[prev] = next;
    entry_[or_dummy(next)].prev = prev;
    stale_min_ = stale_min_ | (entry_[i].day == today_);
    entry_[i].day = kAbsent;
    --size_;
  }
  // j, or the dummy entry if j = -1, by arithmetic: the compiler made a branch of `j >= 0 ? j : n`,
  // and it goes either way at random.
  int or_dummy(int j) const { return j + ((j >> 31) & (n_ + 1)); }
  int rank_of(int i) const { return rank_ ? rank_[i] : i; }
  // (Out of line: inlined, the compiler read both ranks before the keys were compared, a miss
  // on the rank array for every entry walked in a large system, where ties almost never come.)
  [[gnu::noinline]] bool ranks_before(int i, int j) const { return rank_of(i) < rank_of(j); }
  int head_slot(std::int64_t day) const { return n_ + 1 + static_cast<int>(static_cast<std::uint64_t>(day) & mask_); }
  // The smallest (key, index) of today's entries; days without entries are skipped, and after
  // a full turn of empty buckets the next day is found directly.
  void find_min() {
    stale_min_ = false;
    if (size_ == 0) return;
    for (std::uint32_t turned = 0;; ++today_, ++turned) {
      if (turned > mask_) {  // a whole turn without an entry for the day: jump to the next one
        std::int64_t next_day = -1;
        for (int i = 0; i < n_; ++i)
          if (entry_[i].day != kAbsent && (next_day < 0 || entry_[i].day < next_day)) next_day = entry_[i].day;
        today_ = next_day;
        turned = 0;
      }
      int best = -1;
      for (int i = link_[head_slot(today_)]; i >= 0; i = link_[i])
        if (entry_[i].day == today_ && (best < 0 || entry_[i].key < entry_[best].key || (entry_[i].key == entry_[best].key && ranks_before(i, best)))) best = i;
      if (best >= 0) {
        min_ = best;
        return;
      }
    }
  }

  // One record per particle: what an update reads and writes together. The bucket lists are
  // singly linked through link_ (entry i's successor is link_[i]; bucket b's first entry is
  // link_[n + 1 + b]), and prev is the link_ slot that holds i, so insert and remove need no
  // branch on whether a neighbour exists: a missing one is the dummy entry n (and slot n).
  struct Entry {
    double key = 0.0;
    std::int32_t day = kAbsent;  // floor(key / width) (at most 2^30), or kAbsent when not queued
    int prev = -1;               // the link_ slot pointing to this entry
  };
  BigVector<Entry> entry_;
  BigVector<int> link_;
  int n_ = 0;
  std::vector<int> active_;           // rebuild: the particles to queue
  std::uint32_t mask_ = 0;           // bucket count - 1 (a power of 2)
  double inv_width_ = 1.0;
  std::int64_t today_ = 0;           // the day (bucket number) of the next event
  int size_ = 0;
  int min_ = -1;
  bool stale_min_ = true;
  const int* rank_ = nullptr;       // the tie order (see rebuild)
};

}  // namespace kickgas
