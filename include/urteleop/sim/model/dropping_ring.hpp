#pragma once
// A fixed-capacity FIFO for one thread that, when full, drops its oldest entry to make room:
// for event and message queues on the controller cycle, where the newest news matters most and
// nothing may allocate.

#include <array>
#include <cstddef>

namespace urteleop::sim {

template <typename T, std::size_t Capacity>
class DroppingRing {
  static_assert(Capacity > 0);

 public:
  /// Appends a copy of `value`, dropping the oldest entry when full; returns the stored entry.
  T& push(const T& value) {
    if (count_ == Capacity) {
      head_ = (head_ + 1) % Capacity;
      --count_;
    }
    T& slot = items_[(head_ + count_) % Capacity];
    slot = value;
    ++count_;
    return slot;
  }
  /// Moves the oldest entry into `out`; false when empty.
  bool pop(T& out) {
    if (count_ == 0) return false;
    out = items_[head_];
    head_ = (head_ + 1) % Capacity;
    --count_;
    return true;
  }
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  static constexpr std::size_t capacity() { return Capacity; }

 private:
  std::array<T, Capacity> items_{};
  std::size_t head_{0};
  std::size_t count_{0};
};

}  // namespace urteleop::sim
