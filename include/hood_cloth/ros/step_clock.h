// The simulation's fixed time grid under a live stream of body-frame stamps. The garments are
// stepped only at grid times anchor + n * dt (the scene's dt, what the solver and the network
// are made for); inputs at another rate are resampled onto the grid: several steps per input
// when they are slower (the body interpolated between inputs), none for some inputs when they
// are faster. A caller slower than real time is bounded to max_steps per input: the grid is
// moved up to the input (simulated time runs slow) instead of falling ever further behind.
// Time bookkeeping only: no ROS, no simulation.
#pragma once

#include "hood_cloth/core/types.h"

namespace hood_cloth {

class StepClock {
 public:
  struct Options {
    double dt = 1.0 / 30.0;  ///< s, the scene's step (> 0)
    /// Fraction of dt in [0, 0.5]: a grid time at most this much after an input stamp is
    /// stepped to with that input, so stamp jitter does not double or skip steps.
    double tolerance = 0.25;
    double max_gap = 0.5;   ///< s (> 0); a longer pause of the input restarts the clock
    int lead_in_steps = 0;  ///< on a (re)start, grid steps from the rest configuration
    int max_steps = 0;      ///< steps per input at most (0: no limit)
  };

  /// What an input stamp means for the simulation.
  enum class Verdict {
    kStart,      ///< first input: start from rest
    kStep,       ///< later input: take `steps` steps (maybe 0)
    kRepeat,     ///< same stamp as the last input: nothing to step
    kBackwards,  ///< stamp before the last input (a looping bag): restart from rest
    kGap,        ///< more than max_gap after the last input: restart from rest
  };

  struct Plan {
    Verdict verdict = Verdict::kStart;
    double anchor = 0;     ///< s, absolute time of grid index 0
    long first_index = 0;  ///< grid index of the state before the steps
    int steps = 0;         ///< steps to take: to grid indices first_index + 1 .. + steps
    /// s, input stamp minus the grid time after the steps, in [-tolerance * dt, dt):
    /// the output answers the input stamp from the last step by this much.
    double output_offset = 0;
    /// More than max_steps were due: the grid was moved so that `steps` (= max_steps) steps
    /// end at the stamp; the input's motion since the last step is compressed into them.
    bool retimed = false;
    bool restart() const { return verdict != Verdict::kStep && verdict != Verdict::kRepeat; }
    /// Grid time (s, relative to the anchor) after step i of the plan (i in 1..steps; 0: before).
    double relative_time(int i, double dt) const {
      return static_cast<double>(first_index + i) * dt;
    }
  };

  /// Throws Error naming the option that is out of range.
  explicit StepClock(const Options& options);

  /// What to do for an input at absolute time `stamp` (s, finite). `busy` (s) is how long the
  /// caller worked on the previous input: a gap of more than max_gap restarts, unless the
  /// caller was busy for at least half of it; such a gap is the caller's own lag (a solver
  /// slower than real time) and is bounded by max_steps instead. Changes nothing: call commit()
  /// once the steps are taken (an input that could not be used is not committed).
  Plan plan(double stamp, double busy = 0.0) const;
  /// Records that `plan` (from plan(stamp)) was carried out.
  void commit(double stamp, const Plan& plan);
  /// Forgets the stream: the next input starts from rest.
  void restart() { started_ = false; }

  bool started() const { return started_; }
  double anchor() const { return anchor_; }
  long index() const { return index_; }  ///< grid index of the simulation state
  double last_stamp() const { return last_stamp_; }
  const Options& options() const { return options_; }

 private:
  Options options_;
  bool started_ = false;
  double anchor_ = 0, last_stamp_ = 0;
  long index_ = 0;
};

}  // namespace hood_cloth
