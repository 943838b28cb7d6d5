#!/usr/bin/env python3
"""Per-track analysis of `esvio_track_report --samples FILE.csv` (no dependencies).

Prints, for the temporal (left) samples of each track:
  * the frame-to-frame step of the error (e_k - e_{k-1}; at age 2 the error itself, since the
    landmark is fixed at detection) by age, and the share of steps above 1 / 2 / 3 px: a step of
    several pixels is a wrong correspondence (the track jumped), a small one is drift;
  * how straight the drift is: |final error| / sum of |steps| per track of >= 8 samples (1 =
    one direction throughout, about 1 / sqrt(n) = a random walk);
  * the step split along and across the feature's true image motion, by speed, and its
    correlation with the change of that motion (a time-surface feature that lags its point by
    tau moves its error by tau x the change of image velocity);
and, for the stereo samples, the share of right matches more than 2 / 3 px off by age.

    python3 tools/esvio_track_report/samples_analysis.py samples.csv
"""
import collections
import csv
import math
import sys


def mean(a):
    return sum(a) / len(a) if a else float("nan")


def std(a):
    m = mean(a)
    return math.sqrt(sum((x - m) ** 2 for x in a) / len(a)) if a else float("nan")


def corr(a, b):
    ma, mb, sa, sb = mean(a), mean(b), std(a), std(b)
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / len(a) / (sa * sb)


def quantile(sorted_values, q):
    return sorted_values[int(q * (len(sorted_values) - 1))]


def main(path):
    temporal = collections.defaultdict(dict)  # id -> age -> (u, v, ex, ey)
    stereo = collections.defaultdict(list)  # age -> |error|
    with open(path) as f:
        for row in csv.reader(f):
            if not row or row[0].startswith("#"):
                continue
            track, age, kind = int(row[1]), int(row[2]), row[3]
            u, v, ex, ey = map(float, row[4:8])
            if kind == "temporal":
                temporal[track][age] = (u, v, ex, ey)
            else:
                stereo[min(age, 12)].append(math.hypot(ex, ey))

    steps, by_age = [], collections.defaultdict(list)
    straightness = []
    along, across, speed, d_along, d_across = [], [], [], [], []
    for samples in temporal.values():
        path_len, last = 0.0, None
        for age in sorted(samples):
            u, v, ex, ey = samples[age]
            prev = samples.get(age - 1, (0.0, 0.0, 0.0, 0.0) if age == 2 else None)
            if prev is not None:
                s = math.hypot(ex - prev[2], ey - prev[3])
                steps.append(s)
                by_age[min(age, 12)].append(s)
                path_len += s
            last = (ex, ey)
            # Motion: the true image displacement over the last two frames (tracked minus error).
            p1, p2 = samples.get(age - 1), samples.get(age - 2)
            if p1 is None or p2 is None:
                continue
            tu, tv = (u - ex) - (p1[0] - p1[2]), (v - ey) - (p1[1] - p1[3])
            tu1, tv1 = (p1[0] - p1[2]) - (p2[0] - p2[2]), (p1[1] - p1[3]) - (p2[1] - p2[3])
            sp = math.hypot(tu, tv)
            if sp < 1.0:
                continue
            du, dv = ex - p1[2], ey - p1[3]
            along.append((du * tu + dv * tv) / sp)
            across.append((-du * tv + dv * tu) / sp)
            speed.append(sp)
            d_along.append(((tu - tu1) * tu + (tv - tv1) * tv) / sp)
            d_across.append((-(tu - tu1) * tv + (tv - tv1) * tu) / sp)
        if len(samples) >= 8 and path_len > 0 and last is not None:
            straightness.append(math.hypot(*last) / path_len)

    steps.sort()
    print(f"temporal steps: {len(steps)}, median {quantile(steps, 0.5):.3f} px, "
          f"p90 {quantile(steps, 0.9):.3f}, p99 {quantile(steps, 0.99):.3f}, max {steps[-1]:.2f}")
    for t in (1, 2, 3):
        print(f"  share of steps > {t} px: {sum(s > t for s in steps) / len(steps):.4f}")
    print("  by age (12 = 12 and older): median / share > 2 px")
    for age in sorted(by_age):
        a = sorted(by_age[age])
        print(f"    age {age:2d}: n {len(a):6d}  {quantile(a, 0.5):.3f} px  "
              f"{sum(s > 2 for s in a) / len(a):.4f}")
    straightness.sort()
    print(f"drift straightness (|final error| / path), tracks >= 8 samples: {len(straightness)}, "
          f"median {quantile(straightness, 0.5):.2f}")
    if along:
        print(f"step along the motion: mean {mean(along):.3f} std {std(along):.3f} px; across: "
              f"mean {mean(across):.3f} std {std(across):.3f} px ({len(along)} steps)")
        ma, mb = mean(d_along), mean(along)
        slope = sum((x - ma) * (y - mb) for x, y in zip(d_along, along)) / sum(
            (x - ma) ** 2 for x in d_along)
        print(f"  corr(step along, change of motion along) {corr(along, d_along):.3f}, slope "
              f"{slope:.4f} frames; corr across {corr(across, d_across):.3f}")
        for lo, hi in ((1, 5), (5, 10), (10, 20), (20, 40), (40, 1e9)):
            idx = [j for j, s in enumerate(speed) if lo <= s < hi]
            if len(idx) > 50:
                print(f"  speed {lo}-{hi if hi < 1e9 else 'inf'} px/frame: n {len(idx)}, along "
                      f"{mean([along[j] for j in idx]):+.3f} (std {std([along[j] for j in idx]):.3f}),"
                      f" across std {std([across[j] for j in idx]):.3f}")
    print("stereo: share of right matches > 2 / 3 px off, by age")
    for age in sorted(stereo):
        a = stereo[age]
        print(f"    age {age:2d}: n {len(a):6d}  {sum(e > 2 for e in a) / len(a):.4f} / "
              f"{sum(e > 3 for e in a) / len(a):.4f}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: samples_analysis.py SAMPLES.csv")
    main(sys.argv[1])
