#pragma once
// An indexed binary min-heap of particles keyed by the time of each particle's next event.
// One entry per particle, updated in place: no stale entries pile up, however long a window.
// Keys live in the heap array itself (one cache line holds several levels' worth of
// comparisons); ties are broken by particle index, so the order never depends on history.
#include <cstdint>
#include <vector>

namespace kickgas {

class EventHeap {
 public:
  void reset(int n) {
    where_.assign(n, -1);
    heap_.clear();
    heap_.reserve(n);
  }
  bool empty() const { return heap_.empty(); }
  int top() const { return heap_.front().id; }
  double top_key() const { return heap_.front().key; }

  // Builds the heap from every particle i < n whose key(i) is below `limit` (O(n)).
  template <class Key>
  void rebuild(int n, Key&& key, double limit) {
    heap_.clear();
    for (int i = 0; i < n; ++i) {
      const double k = key(i);
      if (k < limit) {
        where_[i] = static_cast<int>(heap_.size());
        heap_.push_back({k, i});
      } else {
        where_[i] = -1;
      }
    }
    for (int s = static_cast<int>(heap_.size()) / 2 - 1; s >= 0; --s) sift_down(s);
  }

  // Sets particle i's key; keys at or beyond `limit` take it out of the heap.
  void update(int i, double key, double limit) {
    const int s = where_[i];
    if (key >= limit) {
      if (s >= 0) remove_at(s);
      return;
    }
    if (s < 0) {
      heap_.push_back({key, i});
      sift_up(static_cast<int>(heap_.size()) - 1);
      return;
    }
    const Entry old = heap_[s];
    heap_[s].key = key;
    if (before(heap_[s], old)) sift_up(s); else sift_down(s);
  }

  std::size_t memory_bytes() const {
    return heap_.capacity() * sizeof(Entry) + where_.capacity() * sizeof(int);
  }

 private:
  struct Entry {
    double key;
    int id;
  };
  static bool before(const Entry& a, const Entry& b) {
    return a.key < b.key || (a.key == b.key && a.id < b.id);
  }
  void sift_up(int s) {
    const Entry e = heap_[s];
    while (s > 0) {
      const int parent = (s - 1) / 2;
      if (!before(e, heap_[parent])) break;
      heap_[s] = heap_[parent];
      where_[heap_[s].id] = s;
      s = parent;
    }
    heap_[s] = e;
    where_[e.id] = s;
  }
  void sift_down(int s) {
    const int n = static_cast<int>(heap_.size());
    const Entry e = heap_[s];
    while (true) {
      int child = 2 * s + 1;
      if (child >= n) break;
      if (child + 1 < n && before(heap_[child + 1], heap_[child])) ++child;
      if (!before(heap_[child], e)) break;
      heap_[s] = heap_[child];
      where_[heap_[s].id] = s;
      s = child;
    }
    heap_[s] = e;
    where_[e.id] = s;
  }
  void remove_at(int s) {
    where_[heap_[s].id] = -1;
    const Entry last = heap_.back();
    heap_.pop_back();
    if (s == static_cast<int>(heap_.size())) return;
    const Entry removed_slot_old = heap_[s];
    heap_[s] = last;
    where_[last.id] = s;
    if (before(last, removed_slot_old)) sift_up(s); else sift_down(s);
  }

  std::vector<int> where_;  // position in heap_, or -1
  std::vector<Entry> heap_;
};

}  // namespace kickgas
