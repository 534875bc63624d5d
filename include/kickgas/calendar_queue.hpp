#pragma once
// The event queue: a calendar queue (Brown 1988) with one entry per particle, keyed by the
// time of the particle's next event in the current window.
//
// Time is cut into buckets of width `width`; an entry with key t lives in bucket floor(t /
// width) modulo the bucket count. The next event is the smallest (key, particle) among the
// entries of the current bucket; buckets are visited in time order. Insertion and removal are
// O(1) (doubly linked lists) and the buckets hold about two entries each, so an update costs a
// few dozen instructions instead of the log2 N sift of a binary heap, which after every event
// sinks the particle's new, later key through every level with two unpredictable compares.
//
// The order is exactly that of a heap on (key, particle index): key1 < key2 implies
// floor(key1 / width) <= floor(key2 / width), and equal keys share a bucket, where the lower
// index wins. Trajectories do not depend on the bucket width.
#include <bit>
#include <cstdint>
#include <limits>
#include <vector>

namespace kickgas {

class CalendarQueue {
 public:
  void reset(int n) {
    next_.assign(n, -1);
    prev_.assign(n, -1);
    day_.assign(n, kAbsent);
    key_.assign(n, 0.0);
    heads_.assign(1, -1);
    mask_ = 0;
    size_ = 0;
    today_ = 0;
    stale_min_ = true;
  }

  // Builds the queue from every particle i < n whose key(i) is below `limit` (O(n)), choosing
  // the bucket width so that the earliest entries have about two per bucket.
  template <class Key>
  void rebuild(int n, Key&& key, double limit) {
    double sum = 0.0;
    size_ = 0;
    for (int i = 0; i < n; ++i) {
      key_[i] = key(i);
      day_[i] = kAbsent;
      if (key_[i] < limit) {
        sum += key_[i];
        ++size_;
      }
    }
    // Pending events are spread over a few mean waiting times: two entries per bucket, and
    // about four mean waiting times before the buckets wrap around.
    const double mean = size_ > 0 ? sum / size_ : 1.0;
    const auto buckets = std::bit_ceil(static_cast<std::uint32_t>(2 * size_ + 2));
    inv_width_ = size_ > 0 && mean > 0.0 ? size_ / (2.0 * mean) : 1.0;
    if (!(inv_width_ < 1e12)) inv_width_ = 1e12;  // all keys (nearly) zero
    heads_.assign(buckets, -1);
    mask_ = buckets - 1;
    today_ = 0;
    size_ = 0;  // counted again by insert
    for (int i = 0; i < n; ++i)
      if (key_[i] < limit) insert(i);
    stale_min_ = true;
  }

  // Sets particle i's key; keys at or beyond `limit` take it out of the queue.
  void update(int i, double key, double limit) {
    if (day_[i] != kAbsent) remove(i);
    key_[i] = key;
    if (key < limit) insert(i);
  }

  bool empty() const { return size_ == 0; }
  int top() {
    if (stale_min_) find_min();
    return min_;
  }
  double top_key() {
    if (stale_min_) find_min();
    return size_ == 0 ? kNone : key_[min_];
  }

  std::size_t memory_bytes() const {
    return (next_.capacity() + prev_.capacity() + heads_.capacity()) * sizeof(int) +
           day_.capacity() * sizeof(std::int64_t) + key_.capacity() * sizeof(double);
  }

 private:
  static constexpr std::int64_t kAbsent = -1;
  static constexpr double kNone = std::numeric_limits<double>::infinity();

  void insert(int i) {
    // An event is never earlier than the one being processed, except a contact predicted at
    // once (t = 0 from round-off overlap) from an older clock: it goes to today's bucket,
    // where it is the smallest key.
    std::int64_t day = static_cast<std::int64_t>(key_[i] * inv_width_);
    if (day < today_) day = today_;
    day_[i] = day;
    int& head = heads_[static_cast<std::size_t>(day) & mask_];
    prev_[i] = -1;
    next_[i] = head;
    if (head >= 0) prev_[head] = i;
    head = i;
    ++size_;
    if (day == today_) stale_min_ = true;
  }
  void remove(int i) {
    if (prev_[i] >= 0) next_[prev_[i]] = next_[i];
    else heads_[static_cast<std::size_t>(day_[i]) & mask_] = next_[i];
    if (next_[i] >= 0) prev_[next_[i]] = prev_[i];
    if (day_[i] == today_) stale_min_ = true;
    day_[i] = kAbsent;
    --size_;
  }
  // The smallest (key, index) of today's entries; days without entries are skipped, and after
  // a full turn of empty buckets the next day is found directly.
  void find_min() {
    stale_min_ = false;
    if (size_ == 0) return;
    for (std::uint32_t turned = 0;; ++today_, ++turned) {
      if (turned > mask_) {  // a whole turn without an entry for the day: jump to the next one
        std::int64_t next_day = -1;
        for (std::size_t i = 0; i < day_.size(); ++i)
          if (day_[i] != kAbsent && (next_day < 0 || day_[i] < next_day)) next_day = day_[i];
        today_ = next_day;
        turned = 0;
      }
      int best = -1;
      for (int i = heads_[static_cast<std::size_t>(today_) & mask_]; i >= 0; i = next_[i])
        if (day_[i] == today_ && (best < 0 || key_[i] < key_[best] || (key_[i] == key_[best] && i < best))) best = i;
      if (best >= 0) {
        min_ = best;
        return;
      }
    }
  }

  std::vector<int> next_, prev_;     // bucket lists
  std::vector<std::int64_t> day_;    // floor(key / width), or kAbsent when not queued
  std::vector<double> key_;
  std::vector<int> heads_;           // first entry of each bucket
  std::uint32_t mask_ = 0;           // bucket count - 1 (a power of 2)
  double inv_width_ = 1.0;
  std::int64_t today_ = 0;           // the day (bucket number) of the next event
  int size_ = 0;
  int min_ = -1;
  bool stale_min_ = true;
};

}  // namespace kickgas
