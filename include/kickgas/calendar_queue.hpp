#pragma once
// The event queue: one entry per particle, keyed by the time of the particle's next event in
// the current window. Two implementations with the same interface and the same order, and
// CalendarQueue (at the bottom), which the engines hold and which picks one by size:
//
// - FlatCalendarQueue, a calendar queue (Brown 1988), for N < 16384: everything is in the
//   caches there, and it is the faster one (the ladder measured 0.86-0.97 times its speed at
//   N = 4096, docs/performance.md, "Large systems").
// - LadderQueue, two levels, for large N: a fine calendar of the near future that stays in the
//   caches, and coarse buckets of appended entries (see the class).
//
// Flat calendar: time is cut into buckets of width `width`; an entry with key t lives in bucket
// floor(t / width) modulo the bucket count. The next event is the smallest (key, particle) among
// the entries of the current bucket; buckets are visited in time order. Insertion and removal
// are O(1) and branch-free (the lists are linked through one array, with a dummy entry), and the
// buckets hold about two entries each, so an update costs a few dozen instructions instead of
// the log2 N sift of a binary heap, which after every event sinks the particle's new, later key
// through every level with two unpredictable compares.
//
// The order is exactly that of a heap on (key, rank of the particle): key1 < key2 implies
// floor(key1 / width) <= floor(key2 / width), and equal keys share a bucket, where the lower
// rank wins (the engine's ranks are the particles' labels, which do not change when it
// renumbers them in memory). Trajectories do not depend on the bucket width, nor on which
// implementation runs.
#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cstdint>
#include <limits>
#include <vector>

#include "kickgas/huge_pages.hpp"
#include "kickgas/prefetch.hpp"

namespace kickgas {

class FlatCalendarQueue {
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
    // (An empty queue keeps its minimum stale: the next insertion, on any day, sets it.)
    stale_min_ = size_ == 0;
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


// The ladder for large systems. In the flat calendar at N = 10^6 an update misses on the head of
// the new day's bucket (a random line among about 2N) and the search on the other entries of
// today's bucket, one miss after the other. Here:
//
// - the fine level is a calendar over one coarse day, 2^12 buckets at most, of nodes that hold
//   their key and particle (a few thousand nodes, in the level-2 cache);
// - later entries are appended to the coarse bucket of their day (a list of chunks of 32
//   entries), beyond the coarse level to the far run; appending writes at a few hundred places
//   that stay in the caches;
// - when the fine level is used up, the next coarse bucket is spread over it; when the coarse
//   level is, it starts again at the far run's earliest day;
// - removal is lazy: each particle has a stamp, raised by every update, and an entry whose stamp
//   is not its particle's is dropped where it is met (spreading reads the stamps of a whole
//   chunk ahead, so their misses overlap; the fine search reads those of today's nodes).
//
// The fine day of key t is floor(t / width) (capped at 2^50) and its coarse day the fine day
// shifted right by the fine level's log2 size, both monotonic in t, so the order is that of the
// flat calendar: (key, rank) within a fine day, the days in turn. Keys earlier than today (a
// contact predicted at once from an older clock) go to today's fine bucket, where they are the
// smallest. Memory: a stamp per particle and 16 bytes per entry, live or stale (about 36 bytes
// per particle at N = 10^6, against 32 for the flat calendar).
class LadderQueue {
 public:
  void reset(int n) {
    n_ = n;
    stamp_.assign(static_cast<std::size_t>(n), 0);
    clear();
    stale_min_ = true;
  }

  // As FlatCalendarQueue::rebuild and rebuild_listed (the same order, the same sizing of the
  // fine width: about two entries per fine bucket near the start).
  template <class Key>
  void rebuild(int n, Key&& key, double limit, const int* rank = nullptr) {
    rank_ = rank;
    clear();
    // Every particle's entry goes, branch-free, to the far run (its slot is reused when the key
    // is outside the window); the levels are sized from the count and mean and the run spread.
    double sum = 0.0;
    int queued = 0;
    for (int i = 0; i < n; ++i) {
      const double k = key(i);
      stage(i, k, limit, queued, sum);
    }
    for (int i = n; i < n_; ++i) stamp_[i] = (stamp_[i] + 1) & kCounter;  // (out of the queue)
    size_ = queued;
    settle(queued, sum, limit);
  }

  template <class Key>
  void rebuild_listed(const int* list, int count, Key&& key, double limit, const int* rank = nullptr) {
    assert(size_ == 0);
    rank_ = rank;
    clear();
    double sum = 0.0;
    int queued = 0;
    for (int a = 0; a < count; ++a) {
      const int i = list[a];
      if (stamp_[i] & kQueued) continue;  // listed before
      const double k = key(i);
      stage(i, k, limit, queued, sum);
    }
    size_ = queued;
    settle(queued, sum, limit);
  }

  // Sets particle i's key (keys at or beyond `limit` take it out): a new entry and a new stamp,
  // which makes any older entry of i stale.
  void update(int i, double key, double limit) {
    std::uint32_t s = stamp_[i];
    size_ -= static_cast<int>(s >> 31);
    s = (s + 1) & kCounter;
    stale_min_ = stale_min_ | (i == min_);
    if (key < limit) {
      s |= kQueued;
      ++size_;
      place(Entry{key, i, s});
    }
    stamp_[i] = s;
  }

  bool empty() const { return size_ == 0; }
  int top() {
    if (stale_min_) find_min();
    return min_;
  }
  double top_key() {
    if (stale_min_) find_min();
    return size_ == 0 ? kNone : min_key_;
  }

  // Read-ahead (hints for the engine's prefetches, docs/performance.md, "Large systems"; the
  // queue is not changed). today(): the fine day of the next event, valid after top() or
  // top_key(). for_each_on_day(day, f) calls f(particle, key, live) for every node of fine day
  // `day`, in no order, stale nodes included (live false), and returns true; for a day outside
  // the fine level (before today's, or in a later coarse day, not yet spread) it lists nothing
  // and returns false. The pops come day by day; the live nodes a day listed are a superset of
  // the entries the pops will return from that day, less the ones inserted into it since
  // (tests/test_locality.cpp).
  std::int64_t today() const { return today_; }
  template <class F>
  bool for_each_on_day(std::int64_t day, F&& f) const {
    if (day < today_) return false;
    const auto b = static_cast<std::uint64_t>(day - fine_base_);
    if (b >= fine_head_.size()) return false;
    for (int k = fine_head_[b]; k >= 0;) {
      const Node& nd = node_[static_cast<std::size_t>(k)];
      f(nd.particle, nd.key, live(nd.particle, nd.stamp));
      k = nd.next;
    }
    return true;
  }
  // The stamp's address of particle i (for a prefetch: for_each_on_day reads it).
  const std::uint32_t* stamp_address(int i) const { return &stamp_[static_cast<std::size_t>(i)]; }

  std::size_t memory_bytes() const {
    return stamp_.capacity() * sizeof(std::uint32_t) + chunk_.capacity() * sizeof(Entry) +
           chunk_next_.capacity() * sizeof(int) + node_.capacity() * sizeof(Node) +
           fine_head_.capacity() * sizeof(int) + coarse_.capacity() * sizeof(Run) +
           spread_.capacity() * sizeof(Spread) + day_start_.capacity() * sizeof(int);
  }

 private:
  // rebuild: particle i with key k goes, branch-free, to the far run, whose slot is reused when
  // k is outside the window (the next particle overwrites it).
  void stage(int i, double k, double limit, int& queued, double& sum) {
    const bool in_window = k < limit;
    const std::uint32_t s = ((stamp_[i] + 1) & kCounter) | (in_window ? kQueued : 0u);
    stamp_[i] = s;
    if (far_.fill == kChunk) extend(far_);
    chunk_[static_cast<std::size_t>(far_.tail) * kChunk + far_.fill] = Entry{k, i, s};
    far_.fill += static_cast<int>(in_window);
    queued += static_cast<int>(in_window);
    sum += in_window ? k : 0.0;
  }
  static constexpr std::uint32_t kQueued = 0x80000000u;
  static constexpr std::uint32_t kCounter = 0x7fffffffu;
  static constexpr double kLastDay = 0x1p50;
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  static constexpr int kChunk = 32;
  static constexpr int kMaxFineShift = 12;
  static constexpr int kPending = 256;

  struct Entry {
    double key;
    int particle;
    std::uint32_t stamp;  // the particle's stamp when queued: the entry is live while they agree
  };
  struct Node {
    double key;
    int particle;
    std::uint32_t stamp;
    int next;
  };
  struct Run {  // a coarse bucket: a list of chunks, all full but the last
    int head = -1, tail = -1, fill = kChunk;
  };

  // Empties every level (one fine and one coarse bucket until settle sizes them).
  void clear() {
    shift_ = 0;
    inv_width_ = 1.0;
    fine_head_.assign(1, -1);
    node_.clear();
    free_node_ = -1;
    coarse_.assign(1, Run{});
    pending_count_ = 0;
    far_ = Run{};
    chunks_used_ = 0;
    free_chunk_ = -1;
    cur_cd_ = coarse_base_ = fine_base_ = today_ = 0;
    size_ = 0;
    min_ = -1;
    stale_min_ = true;
  }

  // After a rebuild's first pass: sizes the levels and spreads the far run over them.
  void settle(int queued, double sum, double limit) {
    const double mean = queued > 0 ? sum / queued : 1.0;
    double inv_width = queued > 0 && mean > 0.0 ? queued / (2.0 * mean) : 1.0;
    if (!(inv_width < 1e12)) inv_width = 1e12;
    const int shift = std::min(kMaxFineShift, static_cast<int>(std::bit_width(static_cast<std::uint32_t>(2 * queued + 1))));
    const double days = limit * inv_width / static_cast<double>(1 << shift);
    const double cap = std::max(16.0, 8.0 * queued / static_cast<double>(1 << shift));
    const int coarse = days < cap ? static_cast<int>(days) + 2 : static_cast<int>(cap);
    shift_ = shift;
    inv_width_ = inv_width;
    fine_head_.assign(std::size_t{1} << shift, -1);
    coarse_.assign(static_cast<std::size_t>(coarse), Run{});
    const Run run = far_;
    far_ = Run{};
    for_each_then_free(run, [&](const Entry& e) { place(e); });
    flush_pending();
    stale_min_ = true;
  }

  std::int64_t fine_day(double key) const {
    return static_cast<std::int64_t>(std::min(key * inv_width_, kLastDay));
  }
  void place(const Entry& e) {
    std::int64_t fd = fine_day(e.key);
    const std::int64_t cd = fd >> shift_;
    if (cd <= cur_cd_) {
      fd = fd < today_ ? today_ : fd;
      push_fine(static_cast<int>(fd - fine_base_), e);
      stale_min_ = stale_min_ | (fd == today_);
    } else {
      pending_[static_cast<std::size_t>(pending_count_++)] = e;
      if (pending_count_ == kPending) flush_pending();
    }
  }
  // Later entries wait in pending_ and go to their coarse buckets kPending at a time: each
  // append's store is a miss (about 2000 buckets at N = 10^6, one line each in use), and in a
  // row of appends the misses overlap, where one per event was waited for. The coarse
  // buckets are read only by next_coarse, which flushes first.
  void flush_pending() {
    const auto coarse = static_cast<std::int64_t>(coarse_.size());
    std::array<Run*, kPending> to;  // (coarse_ is not resized here: the pointers hold)
    for (int a = 0; a < pending_count_; ++a) {  // the buckets, and their slots now (hints only)
      const std::int64_t rel = (fine_day(pending_[static_cast<std::size_t>(a)].key) >> shift_) - coarse_base_;
      Run& r = rel < coarse ? coarse_[static_cast<std::size_t>(rel)] : far_;
      to[static_cast<std::size_t>(a)] = &r;
      if (r.fill < kChunk) prefetch_for_write(&chunk_[static_cast<std::size_t>(r.tail) * kChunk + r.fill]);
    }
    for (int a = 0; a < pending_count_; ++a) append(*to[static_cast<std::size_t>(a)], pending_[static_cast<std::size_t>(a)]);
    pending_count_ = 0;
  }
  void push_fine(int b, const Entry& e) {
    int k = free_node_;
    if (k >= 0) {
      free_node_ = node_[static_cast<std::size_t>(k)].next;
    } else {
      k = static_cast<int>(node_.size());
      node_.emplace_back();
    }
    node_[static_cast<std::size_t>(k)] = Node{e.key, e.particle, e.stamp, fine_head_[static_cast<std::size_t>(b)]};
    fine_head_[static_cast<std::size_t>(b)] = k;
  }
  void append(Run& r, const Entry& e) {
    if (r.fill == kChunk) extend(r);
    chunk_[static_cast<std::size_t>(r.tail) * kChunk + r.fill++] = e;
  }
  void extend(Run& r) {
    int c = free_chunk_;
    if (c >= 0) {
      free_chunk_ = chunk_next_[static_cast<std::size_t>(c)];
    } else {
      c = chunks_used_++;
      if (static_cast<std::size_t>(chunks_used_) > chunk_next_.size()) {
        // (By a quarter: the pool's spare capacity counts in the engine's bytes per particle.)
        const std::size_t grown = std::max<std::size_t>(64, chunk_next_.size() + chunk_next_.size() / 4);
        chunk_next_.reserve(grown);  // (resize alone would double the capacity)
        chunk_next_.resize(grown);
        chunk_.reserve(grown * kChunk);
        chunk_.resize(grown * kChunk);
      }
    }
    chunk_next_[static_cast<std::size_t>(c)] = -1;
    if (r.tail >= 0) chunk_next_[static_cast<std::size_t>(r.tail)] = c;
    else r.head = c;
    r.tail = c;
    r.fill = 0;
  }
  // Visits the entries of run r (live or not), freeing each chunk once read; f may append.
  template <class F>
  void for_each_then_free(const Run& r, F&& f) {
    for (int c = r.head; c >= 0;) {
      const int next = chunk_next_[static_cast<std::size_t>(c)];
      const int count = c == r.tail ? r.fill : kChunk;
      // (An entry is read before f can append over it: the chunk is freed after the loop.)
      for (int a = 0; a < count; ++a) {
        const Entry e = chunk_[static_cast<std::size_t>(c) * kChunk + a];
        f(e);
      }
      chunk_next_[static_cast<std::size_t>(c)] = free_chunk_;
      free_chunk_ = c;
      c = next;
    }
  }
  bool live(int particle, std::uint32_t stamp) const { return stamp_[static_cast<std::size_t>(particle)] == stamp; }

  int rank_of(int i) const { return rank_ ? rank_[i] : i; }
  [[gnu::noinline]] bool ranks_before(int i, int j) const { return rank_of(i) < rank_of(j); }

  void find_min() {
    // (An empty queue keeps its minimum stale: the next insertion, on any day, sets it.)
    stale_min_ = size_ == 0;
    if (size_ == 0) return;
    for (;;) {
      int* link = &fine_head_[static_cast<std::size_t>(today_ - fine_base_)];
      int best = -1;
      for (int k = *link; k >= 0;) {
        Node& nd = node_[static_cast<std::size_t>(k)];
        const int next = nd.next;
        if (!live(nd.particle, nd.stamp)) {
          *link = next;
          nd.next = free_node_;
          free_node_ = k;
        } else {
          if (best < 0) {
            best = k;
          } else {
            const Node& b = node_[static_cast<std::size_t>(best)];
            if (nd.key < b.key || (nd.key == b.key && ranks_before(nd.particle, b.particle))) best = k;
          }
          link = &nd.next;
        }
        k = next;
      }
      if (best >= 0) {
        min_ = node_[static_cast<std::size_t>(best)].particle;
        min_key_ = node_[static_cast<std::size_t>(best)].key;
        return;
      }
      if (++today_ - fine_base_ == static_cast<std::int64_t>(fine_head_.size())) next_coarse();
    }
  }

  // The fine level is empty: spreads the next coarse bucket with a live entry into it.
  void next_coarse() {
    for (;;) {
      ++cur_cd_;
      flush_pending();  // (before a rebase moves the coarse level)
      if (cur_cd_ - coarse_base_ >= static_cast<std::int64_t>(coarse_.size())) rebase();
      fine_base_ = cur_cd_ << shift_;
      today_ = fine_base_;
      Run& slot = coarse_[static_cast<std::size_t>(cur_cd_ - coarse_base_)];
      if (slot.head < 0) continue;
      const Run run = slot;
      slot = Run{};
      // Two passes: the live entries with their fine days, then their nodes by day, so that
      // each day's nodes lie together and in day order (the read-ahead and the pops walk the
      // days in turn: consecutive lines, where nodes in the chunks' order were a miss each).
      spread_.clear();
      day_start_.assign(fine_head_.size() + 1, 0);
      for (int c = run.head; c >= 0;) {
        const int next = chunk_next_[static_cast<std::size_t>(c)];
        // Read ahead: the chunk after next, and the stamps of the next chunk's particles (those
        // loads do not depend on each other, so their misses overlap).
        if (next >= 0) {
          const int after = chunk_next_[static_cast<std::size_t>(next)];
          if (after >= 0)
            for (int line = 0; line < kChunk * static_cast<int>(sizeof(Entry)); line += 64)
              __builtin_prefetch(reinterpret_cast<const char*>(&chunk_[static_cast<std::size_t>(after) * kChunk]) + line);
          for (int a = 0; a < kChunk; ++a)
            __builtin_prefetch(&stamp_[static_cast<std::size_t>(chunk_[static_cast<std::size_t>(next) * kChunk + a].particle)]);
        }
        const int count = c == run.tail ? run.fill : kChunk;
        for (int a = 0; a < count; ++a) {
          const Entry& e = chunk_[static_cast<std::size_t>(c) * kChunk + a];
          if (!live(e.particle, e.stamp)) continue;
          const int b = static_cast<int>(fine_day(e.key) - fine_base_);
          spread_.push_back({e, b});
          ++day_start_[static_cast<std::size_t>(b) + 1];
        }
        chunk_next_[static_cast<std::size_t>(c)] = free_chunk_;
        free_chunk_ = c;
        c = next;
      }
      if (spread_.empty()) continue;
      for (std::size_t b = 1; b < day_start_.size(); ++b) day_start_[b] += day_start_[b - 1];
      node_.resize(spread_.size());
      free_node_ = -1;
      for (const Spread& x : spread_) {  // (each day's nodes linked in a row)
        const int k = day_start_[static_cast<std::size_t>(x.day)]++;
        node_[static_cast<std::size_t>(k)] = Node{x.entry.key, x.entry.particle, x.entry.stamp, k + 1};
      }
      // day_start_[b] is now day b's end, and day b - 1's end its start.
      for (std::size_t b = 0; b + 1 < day_start_.size(); ++b) {
        const int start = b == 0 ? 0 : day_start_[b - 1], end = day_start_[b];
        if (start == end) continue;
        fine_head_[b] = start;
        node_[static_cast<std::size_t>(end) - 1].next = -1;
      }
      return;
    }
  }

  // The coarse level is used up: it starts again at the earliest live day of the far run.
  void rebase() {
    std::int64_t first = std::numeric_limits<std::int64_t>::max();
    for (int c = far_.head; c >= 0; c = chunk_next_[static_cast<std::size_t>(c)]) {
      const int count = c == far_.tail ? far_.fill : kChunk;
      for (int a = 0; a < count; ++a) {
        const Entry& e = chunk_[static_cast<std::size_t>(c) * kChunk + a];
        if (live(e.particle, e.stamp)) first = std::min(first, fine_day(e.key) >> shift_);
      }
    }
    assert(first != std::numeric_limits<std::int64_t>::max());
    coarse_base_ = first;
    cur_cd_ = first - 1;  // (every coarse day from here on is > cur_cd_ while placing)
    const Run run = far_;
    far_ = Run{};
    for_each_then_free(run, [&](const Entry& e) {
      if (live(e.particle, e.stamp)) place(e);
    });
    flush_pending();
    cur_cd_ = first;
  }

  BigVector<std::uint32_t> stamp_;  // per particle: kQueued if queued, and a count of updates
  BigVector<Entry> chunk_;          // the coarse buckets' and the far run's entries, kChunk per chunk
  std::vector<int> chunk_next_;     // the next chunk of a run, or of the free list
  std::vector<Node> node_;          // the fine level's entries
  struct Spread {
    Entry entry;
    int day;  // its fine day, from the fine level's first
  };
  std::vector<Spread> spread_;       // next_coarse's live entries (kept: its capacity)
  std::vector<int> day_start_;       // next_coarse: the first node of each fine day
  std::vector<int> fine_head_;      // the first node of each fine bucket
  std::vector<Run> coarse_;
  std::array<Entry, kPending> pending_;  // entries for the coarse level or beyond, not yet there
  int pending_count_ = 0;
  Run far_;
  int chunks_used_ = 0, free_chunk_ = -1, free_node_ = -1;
  int n_ = 0;
  int shift_ = 0;                   // log2 of the fine buckets per coarse bucket
  double inv_width_ = 1.0;          // 1 / the fine bucket width
  std::int64_t cur_cd_ = 0;         // the coarse day spread over the fine level
  std::int64_t coarse_base_ = 0;    // the coarse day of coarse_[0]
  std::int64_t fine_base_ = 0;      // the first fine day of cur_cd_
  std::int64_t today_ = 0;          // the fine day of the next event
  int size_ = 0;
  int min_ = -1;
  double min_key_ = 0.0;
  bool stale_min_ = true;
  const int* rank_ = nullptr;
};

// The queue the engines use: the flat calendar for small systems, the ladder for large ones.
class CalendarQueue {
 public:
  void reset(int n) { reset(n, n >= kLadderFrom); }
  void reset(int n, bool ladder) {  // (the explicit engine chooses its own threshold)
    ladder_ = ladder;
    if (ladder_) ladder_q_.reset(n); else flat_.reset(n);
  }
  template <class Key>
  void rebuild(int n, Key&& key, double limit, const int* rank = nullptr) {
    if (ladder_) ladder_q_.rebuild(n, key, limit, rank); else flat_.rebuild(n, key, limit, rank);
  }
  template <class Key>
  void rebuild_listed(const int* list, int count, Key&& key, double limit, const int* rank = nullptr) {
    if (ladder_) ladder_q_.rebuild_listed(list, count, key, limit, rank); else flat_.rebuild_listed(list, count, key, limit, rank);
  }
  void update(int i, double key, double limit) {
    if (ladder_) ladder_q_.update(i, key, limit); else flat_.update(i, key, limit);
  }
  bool empty() const { return ladder_ ? ladder_q_.empty() : flat_.empty(); }
  int top() { return ladder_ ? ladder_q_.top() : flat_.top(); }
  double top_key() { return ladder_ ? ladder_q_.top_key() : flat_.top_key(); }
  std::size_t memory_bytes() const { return ladder_ ? ladder_q_.memory_bytes() : flat_.memory_bytes(); }
  // The ladder (large systems), for read-ahead (LadderQueue::for_each_on_day), or null.
  const LadderQueue* ladder() const { return ladder_ ? &ladder_q_ : nullptr; }

 private:
  static constexpr int kLadderFrom = 16384;  // (below, everything is in the caches; measured: top of file)
  bool ladder_ = false;
  FlatCalendarQueue flat_;
  LadderQueue ladder_q_;
};

}  // namespace kickgas
