#pragma once
// The event queue: one pending event per particle (Smallenburg's EDMD, ed-speed.md), kept in
// an event calendar after Paul (2007). Time is cut into buckets of width w counted from a
// base time; an event's bucket is k = floor((t - base) / w), a non-decreasing function of t.
//   * events with k <= cur (the bucket being drained) sit in a small array sorted by (time, id),
//     latest first: the earliest is its last entry (a crowded bucket, beyond kSortedLimit
//     entries, turns the array into a binary heap until it runs empty);
//   * events with cur < k < cur + nb sit unsorted in singly linked lists of entries, one per
//     bucket (slot k mod nb), O(1) to insert; in large systems two (even ids in one, odd in
//     the other), because there each entry is a cache miss and reading a bucket ahead of its
//     turn is a chain of them (about 20): two chains walked side by side halve its length;
//   * later events sit in an overflow list (or two), redistributed every nb buckets.
// Because k is monotonic in t, every event in the array is strictly earlier than every event
// outside it, so its last entry is the global (time, id) minimum: the order of events is a function
// of the state alone and does not depend on the bucket width, which only sets the speed. The
// width adapts to the event rate (from event times, never wall-clock), keeping about eight
// events per bucket.
//
// The queue holds each id's pending event, its time and what the owner needs to carry it out
// (the payload), so that one record serves both. Deletion is lazy: a new time files a new
// entry and
// leaves the old one where it is. An entry is taken for an event only if it agrees with its
// id's current time: a list entry when its bucket is drained (entries whose id moved to another
// bucket are dropped), an entry of the drained bucket when it comes last. So an update writes one list
// head, never the records of other ids (the cache misses that dominate large systems), and the
// array tracks no positions. Two entries of one id with the same time are one event: when the
// first has been taken the id has a new time, or the second is that event itself.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fallens/predictors.hpp"

namespace fallens {

struct NoPayload {};

template <class Payload = NoPayload>
class EventQueue {
  // A record whose size is a power of two up to a cache line is aligned to its size, so that
  // none straddles two lines.
  static constexpr size_t kEventBytes = sizeof(double) + sizeof(Payload);
  static constexpr size_t kEventAlignment =
      (kEventBytes & (kEventBytes - 1)) == 0 && kEventBytes <= 64 ? kEventBytes : alignof(double);

 public:
  struct alignas(kEventAlignment) Event {
    double time = kNever;
    Payload what{};
  };

  // `large`, a speed hint for systems whose list heads are beyond the caches, which leaves the
  // order of events the same: each bucket gets two lists, and each list filing is made a few
  // filings late, its list head fetched in the meantime (file_late()).
  explicit EventQueue(int32_t n, bool large = false)
      : events_(static_cast<size_t>(std::max(n, 0))), chains_(large ? 2 : 1), defer_filings_(large) {
    nb_ = 64;
    while (nb_ < static_cast<int64_t>(n) / 2) nb_ <<= 1;
    heads_.assign(static_cast<size_t>(chains_ * (nb_ + 1)), -1);  // the last ones are the overflow
    draining_.reserve(64);
    entries_.reserve(static_cast<size_t>(entry_limit()) + 1);  // all it will ever hold
  }

  // Sets (or replaces) the pending event of `id`; time = kNever takes it out.
  void update(int32_t id, double time, Payload what = {}) {
    const double old = events_[id].time;
    events_[id] = Event{time, what};
    pending_ += static_cast<int64_t>(time < kNever) - static_cast<int64_t>(old < kNever);
    if (!built_ || !(time < kNever)) return;
    place(id, time, defer_filings_);
    // Entries of ids that moved on wait for their bucket; refiling from scratch bounds them
    // (to two per id: more than the size series leaves, fewer than a falling pile would).
    if (filed_ + filings_ > entry_limit())
      rebucket(base_ + static_cast<double>(cur_) * width_, width_);
  }

  [[nodiscard]] const Event& event(int32_t id) const { return events_[id]; }
  // The owner's part of the record, to change without refiling (the queue never reads it).
  [[nodiscard]] Payload& payload(int32_t id) { return events_[id].what; }
  void prefetch_event(int32_t id) const { __builtin_prefetch(&events_[id]); }

  [[nodiscard]] int32_t top() {
    settle();
    return draining_.empty() ? 0 : earliest().id;
  }
  [[nodiscard]] double top_time() {
    settle();
    return draining_.empty() ? kNever : earliest().time;
  }
  // The likely next event after the top, or -1: the earliest entry after the top that is current
  // and not `skip`'s, among the next few. A prefetch hint only. The engine skips the top's
  // partner: a pair contact is usually predicted by both particles, so the partner's mirror
  // entry comes right after the top, and the collision makes it stale.
  [[nodiscard]] int32_t runner_up(int32_t skip) const {
    constexpr int kVisits = 6;
    if (heap_mode_) return -1;  // a crowded bucket: no hint
    const auto n = static_cast<int32_t>(draining_.size());
    for (int32_t k = n - 2; k >= 0 && k >= n - 1 - kVisits; --k)
      if (draining_[k].id != skip && current(draining_[k])) return draining_[k].id;
    return -1;
  }
  // The events of the bucket being drained (the next few, in no order, maybe some dropped
  // ones) and how many buckets have been drained so far: hints for prefetching only.
  [[nodiscard]] uint32_t drained_buckets() const { return drained_; }
  [[nodiscard]] int32_t current_count() const { return static_cast<int32_t>(draining_.size()); }
  [[nodiscard]] int32_t current_id(int32_t k) const { return draining_[k].id; }
  // Walks the next bucket's lists one step per call, its two chains in turn, prefetching the
  // entry after and the event of the entry's id, so that the bucket is in cache when it starts
  // draining (a linked list is otherwise one dependent cache miss per entry in large systems);
  // calls spaced by some work find each entry arrived. A hint only: it never changes the queue.
  // Returns the id of the entry it stepped over, or -1, so the owner can fetch that id's data too.
  int32_t prefetch_next_bucket() {
    if (!built_) return -1;
    if (walk_bucket_ <= cur_ || (!walking() && walk_bucket_ < cur_ + kWalkAhead)) {
      // Start on the next bucket or, with it walked, go on to the one after: a bucket holds
      // about 20 entries, current and left behind, and the walk has about 25 steps per bucket,
      // so a busy bucket borrows the steps a quiet one left over.
      walk_bucket_ = walk_bucket_ <= cur_ ? cur_ + 1 : walk_bucket_ + 1;
      for (int c = 0; c < chains_; ++c) {
        walkers_[c] = heads_[head_index(walk_bucket_ & (nb_ - 1), c)];
        if (walkers_[c] >= 0) __builtin_prefetch(&entries_[walkers_[c]]);
      }
      return -1;
    }
    if (!walking()) return -1;
    int c = next_chain_;
    if (walkers_[c] < 0) c ^= 1;
    next_chain_ = c ^ 1;
    const Entry& e = entries_[walkers_[c]];
    __builtin_prefetch(&events_[e.id]);
    walkers_[c] = e.next;
    if (walkers_[c] >= 0) __builtin_prefetch(&entries_[walkers_[c]]);
    return e.id;
  }
  [[nodiscard]] size_t bytes() const {
    return events_.capacity() * sizeof(Event) + entries_.capacity() * sizeof(Entry) +
           heads_.capacity() * sizeof(int32_t) +
           (draining_.capacity() + arrivals_.capacity()) * sizeof(TimedEntry);
  }
  // Introspection for tests and tuning.
  [[nodiscard]] double bucket_width() const { return width_; }
  [[nodiscard]] int64_t rebuilds() const { return rebuilds_; }
  [[nodiscard]] int64_t crowded_buckets() const { return crowded_buckets_; }  // drained as a heap
  [[nodiscard]] int64_t entries_filed() const { return filed_; }

 private:
  struct Entry {  // an id filed in a bucket list; 8 bytes
    int32_t id;
    int32_t next;  // the next entry in its list, or in the free list; -1 ends it
  };
  // Some chain of the walked bucket has entries left (with one chain, walkers_[1] stays -1).
  [[nodiscard]] bool walking() const { return walkers_[0] >= 0 || walkers_[1] >= 0; }
  // A list head: chain `id & (chains_ - 1)` of bucket `slot` (slot nb: the overflow).
  static constexpr int kMaxChains = 2;
  [[nodiscard]] size_t head_index(int64_t slot, int32_t id) const {
    return static_cast<size_t>(chains_ * slot + (id & (chains_ - 1)));
  }
  struct TimedEntry {
    double time;
    int32_t id;
  };
  static constexpr int kTargetPerBucket = 8;
  static constexpr int64_t kMaxEntriesPerId = 2;

  static bool before(const TimedEntry& a, const TimedEntry& b) {
    return (a.time < b.time) | ((a.time == b.time) & (a.id < b.id));
  }
  [[nodiscard]] int64_t entry_limit() const { return kMaxEntriesPerId * static_cast<int64_t>(events_.size()) + 64; }
  [[nodiscard]] double rel(double t) const { return (t - base_) * inv_width_; }
  [[nodiscard]] bool current(const TimedEntry& e) const { return events_[e.id].time == e.time; }

  // Drops stale entries at the top until it holds a pending event, drawing on the next
  // buckets when the drained one runs empty.
  void settle() {
    if (!built_) build();
    while (true) {
      while (!draining_.empty() && !current(earliest())) take_earliest();
      if (!draining_.empty() || pending_ == 0) return;
      refill();
    }
  }

  // Files an entry for `id`, whose current time is t < kNever.
  void place(int32_t id, double t, bool late = false) {
    const double r = rel(t);
    if (r < static_cast<double>(cur_ + 1)) {
      file_draining(TimedEntry{t, id});
      return;
    }
    const int64_t slot = r < static_cast<double>(cur_ + nb_) ? static_cast<int64_t>(r) & (nb_ - 1) : nb_;
    if (late) {
      file_late(id, slot);
    } else {
      list_push(id, slot);
    }
  }
  // In large systems the list head is a cache miss per filing (the entry, taken from the free
  // list, is one just released, so in cache). Filing late instead, the head is fetched when the
  // event is filed and written kFilingDelay filings later. Nothing reads a list before its
  // bucket is drained, and refill files the late ones first (rebucket refiles every id anyway).
  static constexpr int kFilingDelay = 4;
  void file_late(int32_t id, int64_t slot) {
    if (filings_ == kFilingDelay) file_oldest();
    filing_ring_[(filing_first_ + filings_) % kFilingDelay] = Filing{id, slot};
    ++filings_;
    __builtin_prefetch(&heads_[head_index(slot, id)], 1);
  }
  void flush_filings() {
    while (filings_ > 0) file_oldest();
  }
  void file_oldest() {
    const Filing& f = filing_ring_[filing_first_];
    list_push(f.id, f.slot);
    filing_first_ = (filing_first_ + 1) % kFilingDelay;
    --filings_;
  }

  void list_push(int32_t id, int64_t slot) {
    if (slot == nb_) ++overflow_length_;
    int32_t e = free_;
    if (e >= 0) {
      free_ = entries_[e].next;
    } else {
      e = static_cast<int32_t>(entries_.size());
      entries_.push_back({});
    }
    int32_t& head = heads_[head_index(slot, id)];
    entries_[e] = Entry{id, head};
    head = e;
    ++filed_;
  }
  void release(int32_t e) {
    entries_[e].next = free_;
    free_ = e;
    --filed_;
  }

  // Files an entry into the bucket being drained, sorted latest first, so that taking the
  // earliest is a pop_back: the entries that come before it move up by one. The bucket holds
  // about eight events and their left-behind entries, so the shift is short, and taking the top
  // costs nothing, where a binary heap's sift takes a step per level, each a coin toss to the
  // branch predictor (the array made the paper's scene about 10 % faster, docs/performance.md). A
  // bucket can still be crowded, by events at one instant (an exactly touching lattice puts
  // thousands there) or a width not yet retuned to a risen event rate, and a sorted array would
  // then cost O(n) a filing: beyond kSortedLimit entries it becomes a heap until it runs empty.
  // (The paper's scene has buckets of 33-64 entries, current and left behind, often enough that
  // a limit of 32 cost it 7 %; 64 costs it under 1 %.)
  static constexpr size_t kSortedLimit = 64;
  // The heap's order: its root (front) is the earliest entry.
  static bool heap_later(const TimedEntry& a, const TimedEntry& b) { return before(b, a); }
  [[nodiscard]] const TimedEntry& earliest() const { return heap_mode_ ? draining_.front() : draining_.back(); }
  void take_earliest() {
    if (heap_mode_) [[unlikely]] {
      std::pop_heap(draining_.begin(), draining_.end(), heap_later);
      draining_.pop_back();
      heap_mode_ = !draining_.empty();
      return;
    }
    draining_.pop_back();
  }
  void file_draining(TimedEntry e) {
    ++draining_inserts_;
    draining_.push_back(e);
    if (heap_mode_) [[unlikely]] {
      std::push_heap(draining_.begin(), draining_.end(), heap_later);
      return;
    }
    if (draining_.size() > kSortedLimit) [[unlikely]] {
      std::make_heap(draining_.begin(), draining_.end(), heap_later);
      heap_mode_ = true;
      ++crowded_buckets_;
      return;
    }
    // Past the entries earlier than e, then past those at its time with a smaller id: the order
    // of before(), with one comparison a step (ties are rare, and the second loop short).
    size_t pos = draining_.size() - 1;
    while (pos > 0 && draining_[pos - 1].time < e.time) {
      draining_[pos] = draining_[pos - 1];
      --pos;
    }
    while (pos > 0 && draining_[pos - 1].time == e.time && draining_[pos - 1].id < e.id) {
      draining_[pos] = draining_[pos - 1];
      --pos;
    }
    draining_[pos] = e;
  }

  // Every nb buckets: moves overflow entries whose time now falls within the calendar into
  // their buckets, and drops those whose id has moved on.
  void redistribute_overflow() {
    overflow_length_ = 0;
    drain(nb_, [this](int32_t id) {
      const double t = events_[id].time;
      if (t < kNever && rel(t) >= static_cast<double>(cur_)) place(id, t);
    });
  }

  // Empties the lists of `slot`, releasing each entry before its id goes to `take` (which may
  // file ids anew, into other lists).
  template <class Take>
  void drain(int64_t slot, Take take) {
    for (int c = 0; c < chains_; ++c) {
      int32_t e = heads_[head_index(slot, c)];
      heads_[head_index(slot, c)] = -1;
      while (e >= 0) {
        const Entry entry = entries_[e];
        release(e);
        take(entry.id);
        e = entry.next;
      }
    }
  }

  // The drained bucket ran empty: advance to the next bucket holding a pending event and move
  // its current entries into the array.
  void refill() {
    flush_filings();
    int64_t empty_run = 0;
    while (draining_.empty()) {
      if (pending_ == 0) return;  // nothing pending at all
      if (empty_run > nb_) {
        // A whole calendar of empty buckets: everything left is in the overflow. Start a new
        // calendar at the earliest pending event.
        double t_min = kNever;
        for (const Event& ev : events_) t_min = std::min(t_min, ev.time);
        rebucket(t_min, width_);
        return;
      }
      ++cur_;
      ++advances_;
      ++drained_;
      ++empty_run;
      if ((cur_ & (nb_ - 1)) == 0) redistribute_overflow();
      const int64_t slot = cur_ & (nb_ - 1);
      const auto k = static_cast<double>(cur_);
      size_t arrived = 0;
      drain(slot, [this, k, &arrived](int32_t id) {
        const double t = events_[id].time;
        // Current only if its id's time is in this very bucket: an id whose time lies
        // earlier is in the array already, one whose time lies later is filed there. Each
        // entry is written and kept by its count, not by a branch: current or not is a coin
        // toss to the branch predictor.
        const double r = rel(t);
        if (arrived == arrivals_.size()) arrivals_.resize(2 * arrivals_.size() + 16);
        arrivals_[arrived] = TimedEntry{t, id};
        arrived += static_cast<size_t>((r >= k) & (r < k + 1.0));
      });
      for (size_t m = 0; m < arrived; ++m) file_draining(arrivals_[m]);
    }
    if (advances_ >= nb_) retune();
  }

  // Keeps about kTargetPerBucket events entering the array per bucket, and the overflow short.
  void retune() {
    const double per_bucket = static_cast<double>(draining_inserts_) / static_cast<double>(advances_);
    const bool crowded_overflow = overflow_length_ > static_cast<int64_t>(events_.size()) / 8;
    advances_ = 0;
    draining_inserts_ = 0;
    const double ratio = per_bucket / kTargetPerBucket;
    if (ratio > 0.5 && ratio < 2.0 && !crowded_overflow) return;
    double w = width_ * kTargetPerBucket / std::max(per_bucket, 0.25);
    if (crowded_overflow) w = std::max(w, 2.0 * width_);
    rebucket(earliest().time, w);
  }

  // First filing of all events (called lazily at the first query).
  void build() {
    built_ = true;
    double t_min = kNever;
    double sum = 0.0;
    int64_t count = 0;
    for (const Event& ev : events_)
      if (ev.time < kNever) t_min = std::min(t_min, ev.time);
    for (const Event& ev : events_)
      if (ev.time < kNever) {
        sum += ev.time - t_min;
        ++count;
      }
    double w = 1.0;
    if (count > 0 && sum > 0.0) w = 2.0 * (sum / static_cast<double>(count)) * kTargetPerBucket / static_cast<double>(count);
    rebucket(t_min < kNever ? t_min : 0.0, w);
  }

  // Refiles every pending event, one entry each, with a new base and width.
  void rebucket(double base, double width) {
    ++rebuilds_;
    if (!(width > 0.0) || !std::isfinite(width)) width = 1.0;
    base_ = base;
    width_ = width;
    inv_width_ = 1.0 / width;
    cur_ = 0;
    advances_ = 0;
    draining_inserts_ = 0;
    overflow_length_ = 0;
    std::fill(heads_.begin(), heads_.end(), -1);
    draining_.clear();
    heap_mode_ = false;
    entries_.clear();
    filings_ = 0;  // their ids are refiled below
    free_ = -1;
    filed_ = 0;
    walk_bucket_ = -1;
    for (int32_t id = 0; id < static_cast<int32_t>(events_.size()); ++id)
      if (events_[id].time < kNever) place(id, events_[id].time);  // times before the base go to the array
    if (draining_.empty()) refill();
  }

  std::vector<Event> events_;  // each id's pending event, time kNever if none
  std::vector<Entry> entries_;  // list entries, live and free
  std::vector<int32_t> heads_;
  std::vector<TimedEntry> draining_;  // the bucket being drained, latest first (or a heap)
  bool heap_mode_ = false;            // draining_ is a binary heap, its root the earliest
  std::vector<TimedEntry> arrivals_;  // refill's scratch: the current entries of a bucket
  int32_t free_ = -1;  // the first free entry
  int64_t filed_ = 0;  // entries in lists, current or not
  int64_t nb_ = 64;  // buckets in the calendar, a power of two
  int64_t cur_ = 0;  // the bucket being drained
  double base_ = 0.0, width_ = 1.0, inv_width_ = 1.0;
  int64_t pending_ = 0;          // ids with a finite time
  int64_t overflow_length_ = 0;  // entries in the overflow, current or not
  int64_t advances_ = 0, draining_inserts_ = 0, rebuilds_ = 0, crowded_buckets_ = 0;
  uint32_t drained_ = 0;  // wraps; compared for change only
  static constexpr int64_t kWalkAhead = 2;  // the walk reaches at most this many buckets ahead
  int64_t walk_bucket_ = -1;  // the bucket prefetch_next_bucket walks, and where it is
  int32_t walkers_[kMaxChains] = {-1, -1};  // the next entry of each chain there, or -1
  int next_chain_ = 0;
  struct Filing {
    int32_t id;
    int64_t slot;
  };
  Filing filing_ring_[kFilingDelay];
  int filing_first_ = 0, filings_ = 0;  // the filings made late: the oldest and how many
  int chains_;  // lists per bucket, 1 or 2
  bool defer_filings_;
  bool built_ = false;
};

}  // namespace fallens
