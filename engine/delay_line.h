// A fixed delay of a whole number of pushes: what goes in comes out
// `delay_steps` pushes later. Holds `initial` until then.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <vector>

namespace raven::engine {

template <typename T>
class DelayLine {
 public:
  DelayLine(int delay_steps, const T& initial) : buffer_(static_cast<size_t>(delay_steps) + 1, initial) {
    if (delay_steps < 0) throw std::invalid_argument("delay line: negative delay");
  }
  // Pushes this step's value and returns the one pushed delay_steps ago.
  T push(const T& value) {
    buffer_[head_] = value;
    head_ = (head_ + 1) % buffer_.size();
    return buffer_[head_];
  }
  int delay_steps() const { return static_cast<int>(buffer_.size()) - 1; }

 private:
  std::vector<T> buffer_;
  size_t head_ = 0;
};

// Number of whole steps of `step_s` in `duration_s`, or -1 if it is not a
// whole multiple (to within 1e-9 relative).
int WholeSteps(double duration_s, double step_s);

}  // namespace raven::engine
