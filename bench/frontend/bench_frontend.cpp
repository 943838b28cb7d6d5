// Front-end cost per stereo frame at 640 x 480 with a realistic event rate.
//
// Input: a synthetic stereo event stream, made once: a random-rectangle texture (log intensity)
// translating at (120, 40) px/s in front of a pinhole rig (f = 320 px, 0.1 m baseline) at 1.6 m,
// so the right view is the left shifted by 20 px; every pixel fires an event whenever its log
// intensity moves by C = 0.3 from its reference (ESIM's model without noise), sampled at 2 kHz.
// The rate is printed as a counter (events/s per camera).
//
// Stages, each its own benchmark, per 33 ms frame (30 Hz):
//   EventProcessing  time-surface update (both cameras) + rendering both 8-bit images
//   TemporalTracking working images + pyramids (both cameras) + KLT left(t-1) -> left(t) with the
//                    forward-backward check and RANSAC (steady state, ~150 tracked features)
//   Detection        masking + goodFeaturesToTrack filling up to 150 features, worst case (no
//                    tracked features: the whole image is searched)
//   StereoMatching   right pyramid + KLT left -> right, right -> left check, epipolar + depth
//   CornerResponse   the detector's Shi-Tomasi response of one working image, against the OpenCV
//                    calls it replaced (baseline, same binary)
//   FullFrame        EventFrontend::process for one frame (all of the above, steady state)
// Each runs with 5 repetitions; the medians are what to read. OpenCV's own thread pool is switched
// off (cv::setNumThreads(0)) so that the numbers are the cost on one core, and CPU time is the
// column to read on a shared machine.
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

#include "estimator/frontend/event_frontend.h"

using namespace esvio;
using namespace esvio::frontend;

namespace {

// One core: OpenCV runs every function sequentially.
const bool kSequential = (cv::setNumThreads(0), true);

constexpr int kW = 640, kH = 480;
constexpr double kFrameRate = 30.0;
constexpr double kDuration = 0.5;

core::RigCalibration rig() {
  core::RigCalibration r;
  for (int i = 0; i < 2; ++i)
    r.cam[i].model = core::CameraModel(kW, kH, core::Vec4(320, 320, 319.5, 239.5),
                                       core::DistortionModel::kRadTan, core::Vec4::Zero());
  r.cam[1].T_CtoI = core::Pose(core::Quat::Identity(), core::Vec3(0.1, 0, 0));
  return r;
}

struct Stream {
  std::array<core::EventArray, 2> events;
  std::vector<std::array<size_t, 2>> frame_end;  ///< index past the last event of each frame
  std::vector<double> frame_t;
  std::vector<std::array<cv::Mat, 2>> images;    ///< time surfaces at each frame
  double rate_per_camera = 0.0;
};

const Stream& stream() {
  static const Stream s = [] {
    Stream st;
    // Texture larger than the view, log intensity.
    cv::Mat tex(kH + 200, kW + 300, CV_32FC1, cv::Scalar(0.3f));
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> ux(0, tex.cols - 1), uy(0, tex.rows - 1), us(10, 60);
    std::uniform_real_distribution<float> ug(0.05f, 1.0f);
    for (int k = 0; k < 70; ++k) {
      // Named draws in gcc's order (last argument first): one call's argument order is
      // unspecified, and clang's differs.
      const float grey = ug(rng);
      const int h = us(rng), w = us(rng), y = uy(rng), x = ux(rng);
      cv::rectangle(tex, cv::Rect(x, y, w, h), cv::Scalar(grey), cv::FILLED);
    }
    cv::GaussianBlur(tex, tex, cv::Size(0, 0), 1.0);
    cv::log(tex + 1e-3f, tex);
    const double vx = 120.0, vy = 40.0, disparity = 20.0, C = 0.3, dt = 0.0005;
    auto view = [&](double t, int cam) {
      cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, -(40 + vx * t + cam * disparity), 0, 1,
                   -(40 + vy * t));
      cv::Mat out;
      cv::warpAffine(tex, out, M, cv::Size(kW, kH), cv::INTER_LINEAR);
      return out;
    };
    std::array<cv::Mat, 2> ref{view(0, 0), view(0, 1)};
    for (double t = dt; t <= kDuration + 1e-9; t += dt)
      for (int cam = 0; cam < 2; ++cam) {
        const cv::Mat L = view(t, cam);
        for (int y = 0; y < kH; ++y) {
          const float* l = L.ptr<float>(y);
          float* r = ref[cam].ptr<float>(y);
          for (int x = 0; x < kW; ++x)
            while (std::abs(l[x] - r[x]) >= C) {
              const int8_t p = l[x] > r[x] ? 1 : -1;
              r[x] += static_cast<float>(p * C);
              st.events[cam].push_back({t, static_cast<uint16_t>(x), static_cast<uint16_t>(y), p});
            }
        }
      }
    st.rate_per_camera = 0.5 * (st.events[0].size() + st.events[1].size()) / kDuration;
    // Frame boundaries and the time-surface images of every frame.
    std::array<TimeSurface, 2> ts{TimeSurface(kW, kH), TimeSurface(kW, kH)};
    std::array<size_t, 2> cur{0, 0};
    for (double tf = 1.0 / kFrameRate; tf <= kDuration; tf += 1.0 / kFrameRate) {
      std::array<size_t, 2> end;
      std::array<cv::Mat, 2> img;
      for (int c = 0; c < 2; ++c) {
        const auto& tv = st.events[c].t;
        end[c] = std::upper_bound(tv.begin(), tv.end(), tf) - tv.begin();
        ts[c].addEvents(st.events[c], cur[c], end[c]);
        cur[c] = end[c];
        img[c] = ts[c].render(tf);
      }
      st.frame_end.push_back(end);
      st.frame_t.push_back(tf);
      st.images.push_back(img);
    }
    return st;
  }();
  return s;
}

void addRate(benchmark::State& state) {
  benchmark::DoNotOptimize(kSequential);
  state.counters["events_per_s_per_cam"] = stream().rate_per_camera;
}

// Event processing frame after frame of the stream: recording the events and, with `render`,
// the two 8-bit images (BM_EventProcessing); without, the recording alone.
void eventProcessing(benchmark::State& state, bool render) {
  const Stream& s = stream();
  std::array<TimeSurface, 2> ts{TimeSurface(kW, kH), TimeSurface(kW, kH)};
  std::array<cv::Mat, 2> img;
  size_t f = 0;
  size_t events = 0;
  for (auto _ : state) {
    for (int c = 0; c < 2; ++c) {
      const size_t begin = f == 0 ? 0 : s.frame_end[f - 1][c];
      ts[c].addEvents(s.events[c], begin, s.frame_end[f][c]);
      if (render) ts[c].render(s.frame_t[f], &img[c]);
      events += s.frame_end[f][c] - begin;
    }
    benchmark::DoNotOptimize(img[0].data);
    benchmark::DoNotOptimize(ts[0].lastTime(0, 0));
    if (++f == s.frame_t.size()) {
      state.PauseTiming();
      f = 0;
      ts[0].reset();
      ts[1].reset();
      state.ResumeTiming();
    }
  }
  addRate(state);
  state.counters["events_per_frame_per_cam"] =
      benchmark::Counter(static_cast<double>(events) / 2, benchmark::Counter::kAvgIterations);
}

void BM_EventProcessing(benchmark::State& state) { eventProcessing(state, true); }

// The two halves of event processing apart: recording the events (linear in their number; time
// per event = time per iteration / (2 x events_per_frame_per_cam)) and rendering the 8-bit images
// (linear in the pixels), per stereo frame of the same stream.
void BM_TimeSurfaceAddEvents(benchmark::State& state) { eventProcessing(state, false); }

void BM_TimeSurfaceRender(benchmark::State& state) {
  const Stream& s = stream();
  std::array<TimeSurface, 2> ts{TimeSurface(kW, kH), TimeSurface(kW, kH)};
  const size_t f = s.frame_t.size() / 2;
  for (int c = 0; c < 2; ++c) ts[c].addEvents(s.events[c], 0, s.frame_end[f][c]);
  std::array<cv::Mat, 2> img;
  for (auto _ : state) {
    for (int c = 0; c < 2; ++c) ts[c].render(s.frame_t[f], &img[c]);
    benchmark::DoNotOptimize(img[0].data);
  }
}

// The detector's corner response of one working image (a time surface of the stream, blurred as
// the tracker blurs it): ShiTomasiResponse against the OpenCV path it replaced
// (cv::cornerMinEigenVal + cv::minMaxLoc + cv::dilate), the baseline in the same binary.
cv::Mat workingImage() {
  const Stream& s = stream();
  cv::Mat w;
  cv::GaussianBlur(s.images[s.frame_t.size() / 2][0], w, cv::Size(3, 3), 0);
  return w;
}
void BM_CornerResponse(benchmark::State& state) {
  const cv::Mat w = workingImage();
  ShiTomasiResponse r;
  for (auto _ : state) {
    r.compute(w, 3);
    benchmark::DoNotOptimize(r.maximum());
  }
}
void BM_CornerResponseOpenCvBaseline(benchmark::State& state) {
  const cv::Mat w = workingImage();
  cv::Mat eig, dil;
  for (auto _ : state) {
    cv::cornerMinEigenVal(w, eig, 3, 3);
    double mx = 0.0;
    cv::minMaxLoc(eig, nullptr, &mx);
    cv::dilate(eig, dil, cv::Mat());
    benchmark::DoNotOptimize(mx);
    benchmark::DoNotOptimize(dil.data);
  }
}

/// Runs the tracker frame by frame; `stage` selects what is timed.
enum Stage { kTemporal, kDetection, kStereo };

void trackerBench(benchmark::State& state, Stage stage) {
  const Stream& s = stream();
  StereoTracker tracker(rig());
  size_t f = 0;
  double tracked = 0, n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    if (f == 0) tracker.reset();
    if (stage == kDetection) tracker.reset();
    const auto& img = s.images[f];
    if (stage == kTemporal) state.ResumeTiming();
    tracker.beginFrame(s.frame_t[f], img[0], img[1]);
    tracker.trackTemporal();
    if (stage == kTemporal) state.PauseTiming();
    if (stage == kDetection) state.ResumeTiming();
    tracker.detectNew();
    if (stage == kDetection) state.PauseTiming();
    if (stage == kStereo) state.ResumeTiming();
    tracker.matchStereo();
    if (stage == kStereo) state.PauseTiming();
    const TrackedFrame out = tracker.endFrame();
    if (f > 0) {
      tracked += tracker.stats().tracked;
      n += 1;
    }
    benchmark::DoNotOptimize(out.features.data());
    if (++f == s.frame_t.size()) f = 0;
    state.ResumeTiming();
  }
  addRate(state);
  state.counters["tracked_per_frame"] = n > 0 ? tracked / n : 0.0;
  state.counters["stereo_matched"] = tracker.stats().stereo_matched;
}

void BM_TemporalTracking(benchmark::State& state) { trackerBench(state, kTemporal); }
void BM_Detection(benchmark::State& state) { trackerBench(state, kDetection); }
void BM_StereoMatching(benchmark::State& state) { trackerBench(state, kStereo); }

void BM_FullFrame(benchmark::State& state) {
  const Stream& s = stream();
  EventFrontend fe(rig());
  size_t f = 0;
  for (auto _ : state) {
    state.PauseTiming();
    if (f == 0) fe = EventFrontend(rig());
    // One frame's events as a batch ending at the frame time.
    std::array<core::EventArray, 2> batch;
    for (int c = 0; c < 2; ++c) {
      const size_t begin = f == 0 ? 0 : s.frame_end[f - 1][c];
      for (size_t k = begin; k < s.frame_end[f][c]; ++k) batch[c].push_back(s.events[c][k]);
    }
    state.ResumeTiming();
    auto frames = fe.process(batch[0], batch[1], s.frame_t[f] + 1e-9);
    benchmark::DoNotOptimize(frames.data());
    if (++f == s.frame_t.size()) f = 0;
  }
  addRate(state);
}

}  // namespace

// Fixed iteration counts (a multiple of the 15 frames): the stages pause the timer around the
// rest of the frame, and an adaptive count would run the untimed part far too often.
BENCHMARK(BM_EventProcessing)->Unit(benchmark::kMillisecond)->Iterations(150)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_TimeSurfaceAddEvents)->Unit(benchmark::kMillisecond)->Iterations(150)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_TimeSurfaceRender)->Unit(benchmark::kMillisecond)->Iterations(150)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_CornerResponse)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_CornerResponseOpenCvBaseline)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_TemporalTracking)->Unit(benchmark::kMillisecond)->Iterations(60)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_Detection)->Unit(benchmark::kMillisecond)->Iterations(60)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_StereoMatching)->Unit(benchmark::kMillisecond)->Iterations(60)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_FullFrame)->Unit(benchmark::kMillisecond)->Iterations(60)->Repetitions(5)->ReportAggregatesOnly(true);
