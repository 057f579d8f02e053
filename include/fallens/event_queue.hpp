#pragma once
// The event queue: one pending event per particle (Smallenburg's EDMD, ed-speed.md), kept in
// an event calendar after Paul (2007). Time is cut into buckets of width w counted from a
// base time; an event's bucket is k = floor((t - base) / w), a non-decreasing function of t.
//   * events with k <= cur (the bucket being drained) sit in a small binary heap ordered by
//     (time, id): the earliest is its root;
//   * events with cur < k < cur + nb sit unsorted in doubly linked lists, one per bucket
//     (slot k mod nb), O(1) to insert and to take out;
//   * later events sit in an overflow list, redistributed every nb buckets.
// Because k is monotonic in t, every event in the heap is strictly earlier than every event
// outside it, so the root is the global (time, id) minimum: the order of events is a function
// of the state alone and does not depend on the bucket width, which only sets the speed. The
// width adapts to the event rate (from event times, never wall-clock), keeping about eight
// events per bucket. No allocation while running once the heap has reached its working size.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fallens/predictors.hpp"

namespace fallens {

class EventQueue {
 public:
  explicit EventQueue(int32_t n) : nodes_(static_cast<size_t>(std::max(n, 0))) {
    nb_ = 64;
    while (nb_ < static_cast<int64_t>(n) / 2) nb_ <<= 1;
    heads_.assign(static_cast<size_t>(nb_) + 1, -1);  // the last list is the overflow
    heap_.reserve(64);
  }

  // Sets (or replaces) the pending event of `id`; time = kNever takes it out.
  void update(int32_t id, double time) {
    Node& node = nodes_[id];
    if (!built_) {
      node.time = time;
      return;
    }
    if (node.prev == kInHeap) {
      const int32_t pos = node.next;
      if (time < kNever && rel(time) < static_cast<double>(cur_ + 1)) {
        const double old = node.time;
        node.time = time;
        heap_[pos].time = time;
        if (before(time, id, old, id)) sift_up(pos);
        else sift_down(pos);
        return;
      }
      heap_erase(pos);
    } else if (node.prev != kAbsent) {
      list_erase(id);
    }
    node.time = time;
    place(id);
    if (heap_.empty()) refill();
  }

  [[nodiscard]] int32_t top() {
    if (!built_) build();
    return heap_.empty() ? 0 : heap_[0].id;
  }
  [[nodiscard]] double top_time() {
    if (!built_) build();
    return heap_.empty() ? kNever : heap_[0].time;
  }
  // The likely next event after the top (the earlier child of the heap root), or -1: a hint
  // for prefetching only.
  [[nodiscard]] int32_t runner_up() const {
    const size_t n = heap_.size();
    if (n < 2) return -1;
    if (n == 2 || before(heap_[1].time, heap_[1].id, heap_[2].time, heap_[2].id)) return heap_[1].id;
    return heap_[2].id;
  }
  // The events of the bucket being drained (the next few, in no order) and how many buckets
  // have been drained so far: hints for prefetching only.
  [[nodiscard]] uint32_t drained_buckets() const { return drained_; }
  [[nodiscard]] int32_t current_count() const { return static_cast<int32_t>(heap_.size()); }
  [[nodiscard]] int32_t current_id(int32_t k) const { return heap_[k].id; }
  // Walks the next bucket's list one step per call, prefetching the node after, so that the
  // bucket is in cache when it starts draining (a linked list is otherwise one dependent
  // cache miss per event in large systems); calls spaced by some work find each node arrived.
  // A hint only: it never changes the queue, and a node that moved on just ends the walk.
  void prefetch_next_bucket() {
    if (!built_) return;
    if (walk_bucket_ != cur_ + 1) {
      walk_bucket_ = cur_ + 1;
      walker_ = heads_[(cur_ + 1) & (nb_ - 1)];
      if (walker_ >= 0) __builtin_prefetch(&nodes_[walker_]);
      return;
    }
    if (walker_ < 0) return;
    const Node& node = nodes_[walker_];
    walker_ = node.prev == kInHeap || node.prev == kAbsent ? -1 : node.next;
    if (walker_ >= 0) __builtin_prefetch(&nodes_[walker_]);
  }
  // Starts loading the queue's record of `id`, and once that has arrived (a later call) its
  // list neighbours, which an update of `id` will touch. A hint only.
  void prefetch_node(int32_t id) const { __builtin_prefetch(&nodes_[id]); }
  void prefetch_list_neighbours(int32_t id) const {
    const Node& node = nodes_[id];
    if (node.prev == kInHeap || node.prev == kAbsent) return;
    if (node.next >= 0) __builtin_prefetch(&nodes_[node.next]);
    if (node.prev >= 0) __builtin_prefetch(&nodes_[node.prev]);
  }
  [[nodiscard]] size_t bytes() const {
    return nodes_.capacity() * sizeof(Node) + heads_.capacity() * sizeof(int32_t) +
           heap_.capacity() * sizeof(Entry);
  }
  // Introspection for tests and tuning.
  [[nodiscard]] double bucket_width() const { return width_; }
  [[nodiscard]] int64_t rebuilds() const { return rebuilds_; }

 private:
  struct Node {  // 16 bytes per particle
    double time = kNever;
    int32_t next = -1;       // next in its list, or the heap position when prev == kInHeap
    int32_t prev = kAbsent;  // previous in its list, kHead - slot for a list head, or a state
  };
  struct Entry {
    double time;
    int32_t id;
  };
  static constexpr int32_t kAbsent = -1, kInHeap = -2, kHead = -3;
  static constexpr int kTargetPerBucket = 8;

  static bool before(double ta, int32_t ia, double tb, int32_t ib) {
    return ta < tb || (ta == tb && ia < ib);
  }
  [[nodiscard]] double rel(double t) const { return (t - base_) * inv_width_; }

  // Files `id` (not in any structure) by its time.
  void place(int32_t id) {
    Node& node = nodes_[id];
    const double t = node.time;
    if (!(t < kNever)) {
      node.prev = kAbsent;
      return;
    }
    const double r = rel(t);
    ++total_;
    if (r < static_cast<double>(cur_ + 1)) {
      heap_push(id, t);
      ++heap_inserts_;
    } else if (r < static_cast<double>(cur_ + nb_)) {
      list_push(id, static_cast<int64_t>(r) & (nb_ - 1));
    } else {
      list_push(id, nb_);
    }
  }

  void list_push(int32_t id, int64_t slot) {
    Node& node = nodes_[id];
    const int32_t h = heads_[slot];
    node.next = h;
    node.prev = kHead - static_cast<int32_t>(slot);
    if (h >= 0) nodes_[h].prev = id;
    heads_[slot] = id;
  }
  void list_erase(int32_t id) {
    Node& node = nodes_[id];
    if (node.next >= 0) nodes_[node.next].prev = node.prev;
    if (node.prev >= 0) nodes_[node.prev].next = node.next;
    else heads_[kHead - node.prev] = node.next;
    node.prev = kAbsent;
    --total_;
  }

  void heap_push(int32_t id, double t) {
    heap_.push_back(Entry{t, id});
    nodes_[id].prev = kInHeap;
    sift_up(static_cast<int32_t>(heap_.size()) - 1);
  }
  void heap_erase(int32_t pos) {
    nodes_[heap_[pos].id].prev = kAbsent;
    --total_;
    const Entry last = heap_.back();
    heap_.pop_back();
    if (pos == static_cast<int32_t>(heap_.size())) return;
    const Entry gone = heap_[pos];
    heap_[pos] = last;
    nodes_[last.id].next = pos;
    if (before(last.time, last.id, gone.time, gone.id)) sift_up(pos);
    else sift_down(pos);
  }
  void sift_up(int32_t pos) {
    const Entry e = heap_[pos];
    while (pos > 0) {
      const int32_t parent = (pos - 1) >> 1;
      if (!before(e.time, e.id, heap_[parent].time, heap_[parent].id)) break;
      heap_[pos] = heap_[parent];
      nodes_[heap_[pos].id].next = pos;
      pos = parent;
    }
    heap_[pos] = e;
    nodes_[e.id].next = pos;
  }
  void sift_down(int32_t pos) {
    const Entry e = heap_[pos];
    const auto n = static_cast<int32_t>(heap_.size());
    while (true) {
      int32_t c = 2 * pos + 1;
      if (c >= n) break;
      if (c + 1 < n && before(heap_[c + 1].time, heap_[c + 1].id, heap_[c].time, heap_[c].id)) ++c;
      if (!before(heap_[c].time, heap_[c].id, e.time, e.id)) break;
      heap_[pos] = heap_[c];
      nodes_[heap_[pos].id].next = pos;
      pos = c;
    }
    heap_[pos] = e;
    nodes_[e.id].next = pos;
  }

  // Moves overflow events that now fall within the calendar into their buckets.
  void redistribute_overflow() {
    int64_t length = 0;
    int32_t id = heads_[nb_];
    while (id >= 0) {
      const int32_t nxt = nodes_[id].next;
      ++length;
      if (rel(nodes_[id].time) < static_cast<double>(cur_ + nb_)) {
        list_erase(id);
        place(id);
      }
      id = nxt;
    }
    overflow_seen_ = std::max(overflow_seen_, length);
  }

  // The heap ran empty: advance to the next non-empty bucket and drain it into the heap.
  void refill() {
    int64_t empty_run = 0;
    while (heap_.empty()) {
      if (total_ == 0) return;  // nothing pending at all
      if (empty_run > nb_) {
        // A whole calendar of empty buckets: everything left is in the overflow. Start a new
        // calendar at the earliest pending event.
        double t_min = kNever;
        for (int32_t id = heads_[nb_]; id >= 0; id = nodes_[id].next) t_min = std::min(t_min, nodes_[id].time);
        rebucket(t_min, width_);
        return;
      }
      ++cur_;
      ++advances_;
      ++drained_;
      ++empty_run;
      if ((cur_ & (nb_ - 1)) == 0) redistribute_overflow();
      const int64_t slot = cur_ & (nb_ - 1);
      int32_t id = heads_[slot];
      heads_[slot] = -1;
      while (id >= 0) {
        const int32_t nxt = nodes_[id].next;
        heap_push(id, nodes_[id].time);
        ++heap_inserts_;
        id = nxt;
      }
    }
    if (advances_ >= nb_) retune();
  }

  // Keeps about kTargetPerBucket events entering the heap per bucket, and the overflow short.
  void retune() {
    const double per_bucket = static_cast<double>(heap_inserts_) / static_cast<double>(advances_);
    const bool crowded_overflow = overflow_seen_ > static_cast<int64_t>(nodes_.size()) / 8;
    advances_ = 0;
    heap_inserts_ = 0;
    overflow_seen_ = 0;
    const double ratio = per_bucket / kTargetPerBucket;
    if (ratio > 0.5 && ratio < 2.0 && !crowded_overflow) return;
    double w = width_ * kTargetPerBucket / std::max(per_bucket, 0.25);
    if (crowded_overflow) w = std::max(w, 2.0 * width_);
    rebucket(heap_[0].time, w);
  }

  // First filing of all events (called lazily at the first query).
  void build() {
    built_ = true;
    double t_min = kNever;
    double sum = 0.0;
    int64_t count = 0;
    for (const Node& node : nodes_)
      if (node.time < kNever) t_min = std::min(t_min, node.time);
    for (const Node& node : nodes_)
      if (node.time < kNever) {
        sum += node.time - t_min;
        ++count;
      }
    double w = 1.0;
    if (count > 0 && sum > 0.0) w = 2.0 * (sum / static_cast<double>(count)) * kTargetPerBucket / static_cast<double>(count);
    for (Node& node : nodes_) node.prev = kAbsent;
    rebucket(t_min < kNever ? t_min : 0.0, w);
  }

  // Refiles every event with a new base and width.
  void rebucket(double base, double width) {
    ++rebuilds_;
    if (!(width > 0.0) || !std::isfinite(width)) width = 1.0;
    base_ = base;
    width_ = width;
    inv_width_ = 1.0 / width;
    cur_ = 0;
    advances_ = 0;
    heap_inserts_ = 0;
    overflow_seen_ = 0;
    total_ = 0;
    std::fill(heads_.begin(), heads_.end(), -1);
    heap_.clear();
    for (int32_t id = 0; id < static_cast<int32_t>(nodes_.size()); ++id) {
      nodes_[id].prev = kAbsent;
      // Events before the base (none in practice) go to the heap via rel < 1.
      place(id);
    }
    if (heap_.empty()) refill();
  }

  std::vector<Node> nodes_;
  std::vector<int32_t> heads_;
  std::vector<Entry> heap_;
  int64_t nb_ = 64;  // buckets in the calendar, a power of two
  int64_t cur_ = 0;  // the bucket being drained
  double base_ = 0.0, width_ = 1.0, inv_width_ = 1.0;
  int64_t total_ = 0;          // events filed (finite times)
  int64_t overflow_seen_ = 0;  // longest overflow list walked since the last retune
  int64_t advances_ = 0, heap_inserts_ = 0, rebuilds_ = 0;
  uint32_t drained_ = 0;  // wraps; compared for change only
  int64_t walk_bucket_ = -1;  // the bucket prefetch_next_bucket walks, and where it is
  int32_t walker_ = -1;
  bool built_ = false;
};

}  // namespace fallens
