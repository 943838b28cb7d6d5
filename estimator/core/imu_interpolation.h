#pragma once
// Samples of a time-ordered IMU stream between its samples: the one interpolation the filter's
// propagator, the dynamic initialiser and the front-end's gyro prediction share.
//
// Between two samples the measurement is taken to vary linearly (the model of the propagator's
// trapezoidal step): m(t) = (1 - u) m_a + u m_b, u = (t - t_a) / (t_b - t_a). Outside the stream
// the first / last sample may be held for a bounded time. A gap (two consecutive samples further
// apart than a bound) is not bridged: one trapezoid, or one linear rate, over a dropout is not a
// motion model.
#include <deque>
#include <vector>

#include "estimator/core/imu.h"

namespace esvio::core {

/// m(t) between a and b (a.t < b.t; t in [a.t, b.t] for an interpolation, but the formula is
/// evaluated for any t). out.t = t.
ImuSample interpolateImu(const ImuSample& a, const ImuSample& b, double t);

/// The measurement at t from `buf` (strictly increasing times): interpolated between the two
/// samples that bracket t; at or before the first sample (after the last) that sample with time
/// t, if it is at most max_hold away. False when buf is empty or t is further outside.
bool imuAt(const std::deque<ImuSample>& buf, double t, double max_hold, ImuSample* out);

/// Longest interval between consecutive samples of buf from the last sample at or before t0 (the
/// first sample if none) to the first at or after t1 (the last if none); 0 with fewer than two
/// samples.
double largestImuGap(const std::deque<ImuSample>& buf, double t0, double t1);

enum class ImuSpan { kOk, kNotCovered, kGap };

/// The samples that integrate [t0, t1] (t0 <= t1): imuAt(t0), every sample strictly inside
/// (t0, t1), and imuAt(t1) when t1 > t0. kNotCovered when an end is more than max_hold outside
/// buf, kGap when largestImuGap(t0, t1) > max_gap (checked first; *seq is then empty).
ImuSpan collectImu(const std::deque<ImuSample>& buf, double t0, double t1, double max_hold,
                   double max_gap, std::vector<ImuSample>* seq);

}  // namespace esvio::core
