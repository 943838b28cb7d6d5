#include "simulator/sim/post_noise.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <stdexcept>
#include <variant>

#include "estimator/io/calibration_io.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/trajectory_io.h"
#include "estimator/io/yaml_strict.h"
#include "simulator/motion/portable_rng.h"
#include "simulator/sim/noise_config.h"

namespace fs = std::filesystem;

namespace esvio::sim {

// =============================================================================================
// The noise specification
// =============================================================================================

namespace {

struct GeneratorField {
  const char* name;
  double EventGeneratorOptions::*member;
};
constexpr GeneratorField kGeneratorFields[] = {
    {"C_pos", &EventGeneratorOptions::C_pos},
    {"C_neg", &EventGeneratorOptions::C_neg},
    {"threshold_mismatch", &EventGeneratorOptions::threshold_mismatch},
    {"threshold_noise", &EventGeneratorOptions::threshold_noise},
    {"min_threshold", &EventGeneratorOptions::min_threshold},
    {"refractory_period", &EventGeneratorOptions::refractory_period},
    {"log_eps", &EventGeneratorOptions::log_eps},
    {"lowpass_cutoff_hz", &EventGeneratorOptions::lowpass_cutoff_hz},
};

bool hasKey(const YAML::Node& root, const char* block, const char* key) {
  const YAML::Node b = root[block];
  return b && b.IsMap() && b[key];
}

std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

PostNoiseSpec loadPostNoiseSpec(const std::string& spec) {
  // loadNoiseConfig checks the syntax, the keys and the values, with its one-line errors.
  const NoiseConfig cfg = loadNoiseConfig(spec);
  YAML::Node root;  // null for a preset name: nothing is explicit
  if (spec.find('/') != std::string::npos || spec.ends_with(".yaml") || spec.ends_with(".yml"))
    root = io::yaml::loadFile(spec, "noise config");

  PostNoiseSpec out;
  out.name = spec;
  EventGeneratorOptions ideal;
  eventGeneratorPreset("clean", &ideal);
  for (const GeneratorField& f : kGeneratorFields) {
    const double v = cfg.events.*f.member;
    if (v == ideal.*f.member) continue;
    if (root && hasKey(root, "events", f.name))
      throw io::InputError(spec, std::string("events.") + f.name,
                           "simulation-time only (needs the renders and the per-pixel state of "
                           "the event generator): esvio_noise cannot apply it; set it in esvio_sim "
                           "--noise, or remove it (ideal pixel: " +
                               shortNumber(ideal.*f.member) + ")");
    out.not_applied.emplace_back(std::string("events.") + f.name, v);
  }
  out.applied = cfg.noise;
  if (cfg.noise.shot_dark_gain != 0.0) {
    if (root && hasKey(root, "noise", "shot_dark_gain"))
      throw io::InputError(spec, "noise.shot_dark_gain",
                           "simulation-time only (the shot rate's dependence on the rendered "
                           "intensity): esvio_noise cannot apply it; set it to 0 (shot noise is "
                           "then uniform at shot_rate_hz) or set it in esvio_sim --noise");
    out.not_applied.emplace_back("noise.shot_dark_gain", cfg.noise.shot_dark_gain);
    out.applied.shot_dark_gain = 0.0;
  }
  return out;
}

std::string PostNoiseOptions::validate() const {
  if (std::string e = noise.validate(); !e.empty()) return "noise." + e;
  if (noise.shot_dark_gain != 0.0)
    return "noise.shot_dark_gain: must be 0 after the fact (it needs the rendered intensity)";
  if (!(chunk_duration >= 1e-3) || !std::isfinite(chunk_duration) ||
      std::abs(chunk_duration * 1e3 - std::round(chunk_duration * 1e3)) > 1e-9)
    return "chunk_duration: must be a whole number of milliseconds >= 1 ms";
  if (chunk_events == 0) return "chunk_events: must be > 0";
  if (threads != 1 && threads != 2) return "threads: must be 1 or 2";
  return "";
}

// =============================================================================================
// meta.yaml carried over with its types
// =============================================================================================

namespace {

bool validMetaSegment(const std::string& s) {
  return !s.empty() && s.find_first_not_of(
                           "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                           "0123456789_-") == std::string::npos;
}

std::optional<double> parseDouble(const std::string& s) {
  double v = 0.0;
  if (io::yaml::parseNumber(s, &v) != io::yaml::NumberText::kNumber) return std::nullopt;
  return v;
}

/// A scalar as writeMetaYaml would have written it: quoted -> text; plain -> integer, number,
/// flag, else text. So "seed: 3" stays an integer and "scene: \"x\"" a string.
io::MetaValue typedScalar(const YAML::Node& n) {
  const std::string& s = n.Scalar();
  if (n.Tag() == "!") return s;  // quoted
  int64_t i = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), i);
  if (!s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size()) return i;
  if (const auto d = parseDouble(s)) return *d;
  if (bool b = false; io::yaml::parseBool(s, &b)) return b;
  return s;
}

void typedFlatten(const std::string& file, const YAML::Node& n, const std::string& prefix,
                  io::MetaMap* out) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = kv.first.Scalar();
      const std::string path = prefix.empty() ? key : prefix + "." + key;
      if (!validMetaSegment(key))
        throw io::InputError(file, path, "key cannot be carried over (only [A-Za-z0-9_-])");
      typedFlatten(file, kv.second, path, out);
    }
    return;
  }
  if (prefix.empty()) return;
  if (n.IsSequence()) {
    std::vector<double> list;
    bool numbers = true;
    std::string text = "[";
    for (std::size_t k = 0; k < n.size(); ++k) {
      const std::optional<double> d = n[k].IsScalar() ? parseDouble(n[k].Scalar()) : std::nullopt;
      numbers = numbers && d;
      if (d) list.push_back(*d);
      text += (k ? ", " : "") + (n[k].IsScalar() ? n[k].Scalar() : std::string("..."));
    }
    if (numbers)
      (*out)[prefix] = list;
    else
      (*out)[prefix] = text + "]";
    return;
  }
  (*out)[prefix] = n.IsScalar() ? typedScalar(n) : io::MetaValue(std::string());
}

io::MetaMap readTypedMeta(const std::string& path) {
  // The house errors (readMetaYaml's): a missing file, bad YAML, duplicate keys, alias bombs.
  const YAML::Node root = io::yaml::loadFile(path, "meta.yaml");
  if (!root.IsMap() && !root.IsNull()) throw io::InputError(path, "", "expected a YAML map");
  io::MetaMap out;
  typedFlatten(path, root, "", &out);
  return out;
}

std::optional<double> metaNumber(const io::MetaMap& m, const std::string& key) {
  const auto it = m.find(key);
  if (it == m.end()) return std::nullopt;
  if (const double* d = std::get_if<double>(&it->second)) return *d;
  if (const int64_t* i = std::get_if<int64_t>(&it->second)) return static_cast<double>(*i);
  return std::nullopt;
}

std::string labelLegend() {
  std::string s;
  for (int i = 0; i < kNumEventLabels; ++i) {
    if (i) s += ", ";
    s += std::to_string(i) + " " + toString(static_cast<EventLabel>(i));
  }
  return s;
}

const char* camName(int i) { return i == 0 ? "left" : "right"; }

}  // namespace

// =============================================================================================
// PostNoise
// =============================================================================================

struct PostNoise::Impl {
  std::string in_dir;
  PostNoiseOptions opt;
  io::DatasetPaths in;
  core::RigCalibration rig;
  std::optional<io::MetaMap> meta;
  std::optional<io::DsecEventReader> events[2];
  std::optional<io::DsecLabelReader> labels[2];
  double t_begin = 0.0, t_end = 0.0;  ///< IMU clock
  std::string span_source;
  std::size_t done = 0;

  void openCamera(int i);
  void findSpan();
  void processCamera(int i, const std::string& partial, PostNoiseCameraStats* st,
                     const std::function<void(std::size_t)>& progress);
  io::MetaMap outputMeta(const PostNoiseStats& stats) const;
};

PostNoise::PostNoise(const std::string& in_dir, const PostNoiseOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (std::string e = options.validate(); !e.empty())
    throw std::invalid_argument("PostNoiseOptions." + e);
  m.in_dir = in_dir;
  m.opt = options;
  m.in = io::DatasetPaths::fromDirectory(in_dir);
  m.in.checkComplete(/*require_groundtruth=*/false);
  io::CalibrationReadOptions co;
  co.warn_on_stderr = false;
  m.rig = io::readRigCalibration(m.in.calib, co);
  if (fs::exists(m.in.meta)) m.meta = readTypedMeta(m.in.meta);
  for (int i = 0; i < 2; ++i) m.openCamera(i);
  m.findSpan();
}

PostNoise::~PostNoise() = default;

void PostNoise::Impl::openCamera(int i) {
  const core::CameraModel& cam = rig.cam[i].model;
  const std::string& ev = i == 0 ? in.events_left : in.events_right;
  const std::string& lb = i == 0 ? in.labels_left : in.labels_right;
  events[i].emplace(ev, cam.width(), cam.height());
  if (fs::exists(lb)) {
    labels[i].emplace(lb);
    if (labels[i]->size() != events[i]->size())
      throw io::InputError(lb, "/labels",
                           std::to_string(labels[i]->size()) + " labels for " +
                               std::to_string(events[i]->size()) + " events in " +
                               fs::path(ev).filename().string());
  }
}

void PostNoise::Impl::findSpan() {
  // The span the Simulation added noise over is [t_start, t_start + duration] in the IMU clock:
  // t_start is the first ground-truth pose and duration is in meta.yaml (esvio_sim writes both
  // exactly). Without them (a recording), the IMU's first and last stamps.
  std::optional<double> duration = meta ? metaNumber(*meta, "duration") : std::nullopt;
  if (fs::exists(in.groundtruth)) {
    const core::Trajectory gt = io::readTrajectory(in.groundtruth);
    if (duration && !gt.empty()) {
      if (!(*duration > 0.0))
        throw io::InputError(in.meta, "duration",
                             "must be > 0 (got " + shortNumber(*duration) + ")");
      t_begin = gt.front().t;
      t_end = t_begin + *duration;
      span_source = "groundtruth + meta duration";
    }
  }
  // The IMU file is read in any case: it is copied into the output, so it must be valid.
  io::ImuCsvReader imu(in.imu);
  core::ImuSample s;
  std::optional<double> first, last;
  while (imu.next(&s)) {
    if (!first) first = s.t;
    last = s.t;
  }
  if (span_source.empty() && first) {
    t_begin = *first;
    t_end = *last;
    span_source = "imu";
  }
  if (span_source.empty()) {
    // Neither: the events' own span, in the IMU clock.
    bool any = false;
    for (int i = 0; i < 2; ++i) {
      if (events[i]->size() == 0) continue;
      const double a = events[i]->tFirst() + rig.timeshift_cam_imu;
      const double b = events[i]->tLast() + rig.timeshift_cam_imu;
      t_begin = any ? std::min(t_begin, a) : a;
      t_end = any ? std::max(t_end, b) : b;
      any = true;
    }
    if (!any)
      throw io::InputError(in.dir, "", "no time span to add noise over: no events, no IMU samples");
    span_source = "events";
  }
}

std::size_t PostNoise::inputEvents() const {
  return impl_->events[0]->size() + impl_->events[1]->size();
}

double PostNoise::spanDuration() const { return impl_->t_end - impl_->t_begin; }

void PostNoise::Impl::processCamera(int i, const std::string& partial, PostNoiseCameraStats* st,
                                    const std::function<void(std::size_t)>& progress) {
  io::DsecEventReader& reader = *events[i];
  std::optional<io::DsecLabelReader>& label_reader = labels[i];
  const core::CameraModel& cam = rig.cam[i].model;
  const std::string& ev_path = reader.path();
  const std::size_t n = reader.size();
  const int64_t off = reader.tOffsetUs();
  st->events_in = n;
  st->had_labels = label_reader.has_value();

  // Times relative to t_offset in microseconds (what the file stores). Chunk ends are
  // half-integers, so no stored event lies on one; the interval (s, e] of the injector then
  // holds exactly the events with s < t_rel < e.
  const auto rel = [&](double t) { return t * 1e6 - static_cast<double>(off); };
  const auto sec = [&](double r) { return (static_cast<double>(off) + r) / 1e6; };
  const auto relOf = [&](double t) { return std::llround(t * 1e6) - off; };
  const double td = rig.timeshift_cam_imu;  // t_cam = t_imu - td
  double x = rel(t_begin - td), y = rel(t_end - td);
  if (n > 0) {
    x = std::min(x, static_cast<double>(relOf(reader.tFirst())) - 0.5);
    y = std::max(y, static_cast<double>(relOf(reader.tLast())));
  }
  // Not before t_offset - 0.5 us: earlier times cannot be stored.
  const double L = std::max(std::floor(x - 0.5) + 0.5, -0.5);
  const double U = std::ceil(y + 0.5) - 0.5;
  st->t_begin = sec(L);
  st->t_end = sec(U);

  NoiseOptions nz = opt.noise;
  nz.seed = PortableRng::mixSeed(opt.seed, 20 + i);  // as the Simulation seeds camera i
  NoiseInjector injector(cam.width(), cam.height(), nz);
  st->hot_pixels = injector.hotPixels();

  io::DsecEventWriter::Options eo;
  eo.width = cam.width();
  eo.height = cam.height();
  eo.compression = opt.compression;
  eo.t_offset_us = off;
  io::DsecEventWriter ev_out((fs::path(partial) / fs::path(ev_path).filename()).string(), eo);
  io::DsecLabelWriter::Options lo;
  lo.compression = opt.compression;
  lo.legend = labelLegend();
  io::DsecLabelWriter lb_out(
      (fs::path(partial) / (i == 0 ? "labels_left.h5" : "labels_right.h5")).string(), lo);

  // Millisecond boundaries 1000 m - 0.5 inside (L, U); idx(m) = first event at or after it.
  const std::vector<uint64_t>& ms = reader.msToIdx();
  const auto idx = [&](int64_t m) -> std::size_t {
    if (m <= 0) return 0;
    if (m >= static_cast<int64_t>(ms.size())) return n;
    return static_cast<std::size_t>(ms[static_cast<std::size_t>(m)]);
  };
  const int64_t m_lo = static_cast<int64_t>(std::floor((L + 0.5) / 1000.0)) + 1;
  const int64_t m_hi = static_cast<int64_t>(std::ceil((U + 0.5) / 1000.0)) - 1;
  const int64_t chunk_ms = std::llround(opt.chunk_duration * 1e3);

  struct Chunk {
    double s = 0.0, e = 0.0;  // rel us
    std::size_t begin = 0, end = 0;
    core::EventArray ev;
    std::vector<uint8_t> labels_in, labels_out;
  };
  int64_t m_prev = m_lo - 1;
  double s = L;
  std::size_t begin = 0;
  bool finished = !(U > L);
  // The next chunk's bounds, without reading events.
  // Boundary m_hi + 1 stands for U, the end of the span.
  const auto idxOrEnd = [&](int64_t m) { return m > m_hi ? n : idx(m); };
  const auto nextChunk = [&](Chunk* c) {
    int64_t m = std::min(m_prev + chunk_ms, m_hi + 1);
    if (idxOrEnd(m) - begin > opt.chunk_events) {
      // The first boundary past the cap, then one millisecond back unless that is no progress.
      int64_t lo = m_prev + 1, hi = m;
      while (lo < hi) {
        const int64_t mid = lo + (hi - lo) / 2;
        if (idxOrEnd(mid) - begin > opt.chunk_events)
          hi = mid;
        else
          lo = mid + 1;
      }
      m = lo - 1 > m_prev ? lo - 1 : lo;
    }
    c->s = s;
    c->begin = begin;
    if (m > m_hi) {
      c->e = U;
      c->end = n;
      finished = true;
    } else {
      c->e = 1000.0 * static_cast<double>(m) - 0.5;
      c->end = idx(m);
      m_prev = m;
    }
    s = c->e;
    begin = c->end;
  };
  const auto read = [&](Chunk* c) {
    if (c->end < c->begin)
      throw io::InputError(ev_path, "/ms_to_idx", "decreasing near t = " + io::timeText(sec(c->s)));
    c->ev = reader.readIndexRange(c->begin, c->end);
    if (!c->ev.empty()) {
      const double first = static_cast<double>(relOf(c->ev.t.front()));
      const double last = static_cast<double>(relOf(c->ev.t.back()));
      if (!(first > c->s && last < c->e))
        throw io::InputError(ev_path, "/ms_to_idx",
                             "disagrees with /events/t between t = " + io::timeText(sec(c->s)) +
                                 " and " + io::timeText(sec(c->e)) + " s");
    }
    if (label_reader) {
      c->labels_in = label_reader->read(c->begin, c->end);
      for (std::size_t k = 0; k < c->labels_in.size(); ++k)
        if (c->labels_in[k] >= kNumEventLabels)
          throw io::InputError(i == 0 ? in.labels_left : in.labels_right,
                               "/labels[" + std::to_string(c->begin + k) + "]",
                               "label " + std::to_string(c->labels_in[k]) + " is not one of 0.." +
                                   std::to_string(kNumEventLabels - 1));
    }
    for (uint8_t l : c->labels_in) st->labels_in[l]++;
    if (!label_reader) st->labels_in[static_cast<int>(EventLabel::kSignal)] += c->ev.size();
    st->max_chunk_events = std::max(st->max_chunk_events, c->ev.size());
    ++st->chunks;
  };
  const auto inject = [&](Chunk* c) {
    injector.apply(sec(c->s), sec(c->e), cv::Mat(), &c->ev, &c->labels_out,
                   label_reader ? &c->labels_in : nullptr);
    // The first chunk may start half a microsecond before t_offset; nothing may be stored there.
    const double t_min = static_cast<double>(off) / 1e6;
    for (std::size_t k = 0; k < c->ev.size() && relOf(c->ev.t[k]) < 0; ++k) c->ev.t[k] = t_min;
  };
  const auto write = [&](Chunk* c) {
    ev_out.append(c->ev);
    lb_out.append(c->labels_out);
    st->events_out += c->ev.size();
    for (uint8_t l : c->labels_out) st->labels_out[l]++;
    done += c->end - c->begin;
    if (progress) progress(done);
  };

  if (opt.threads == 1) {
    while (!finished) {
      Chunk c;
      nextChunk(&c);
      read(&c);
      inject(&c);
      write(&c);
    }
  } else {
    // The worker injects chunk k while this thread (the only one calling HDF5) writes chunk k-1
    // and reads chunk k+1. One injection at a time, in chunk order: the same draws as above.
    std::unique_ptr<Chunk> ready;  // injected, to be written
    std::unique_ptr<Chunk> busy;   // being injected
    std::future<void> job;
    while (!finished || busy) {
      std::unique_ptr<Chunk> next;
      if (!finished) {
        next = std::make_unique<Chunk>();
        nextChunk(next.get());
        read(next.get());
      }
      if (busy) {
        job.get();
        ready = std::move(busy);
      }
      if (next) {
        busy = std::move(next);
        job = std::async(std::launch::async, [&inject, c = busy.get()] { inject(c); });
      }
      if (ready) {
        write(ready.get());
        ready.reset();
      }
    }
  }
  ev_out.close();
  lb_out.close();
}

io::MetaMap PostNoise::Impl::outputMeta(const PostNoiseStats& stats) const {
  io::MetaMap out;
  if (meta) {
    for (const auto& [key, value] : *meta) {
      out["source." + key] = value;
      // What describes the recording itself stays at the top, for the tools that read it
      // (esvio_track_report reads "scene"; a second esvio_noise reads "duration").
      if (key == "scene" || key == "rig" || key == "trajectory" || key == "duration" ||
          key.starts_with("gt_features."))
        out[key] = value;
    }
  }
  out["generator"] = std::string("esvio_noise");
  out["input"] = in_dir;
  out["seed"] = static_cast<int64_t>(opt.seed);
  out["noise.name"] = opt.noise_name;
  const NoiseOptions& n = opt.noise;
  out["noise.background.shot_rate_hz"] = n.shot_rate_hz;
  out["noise.background.shot_dark_gain"] = n.shot_dark_gain;
  out["noise.background.leak_rate_hz"] = n.leak_rate_hz;
  out["noise.background.hot_pixel_fraction"] = n.hot_pixel_fraction;
  out["noise.background.hot_pixel_rate_hz"] = n.hot_pixel_rate_hz;
  out["noise.background.timestamp_jitter"] = n.timestamp_jitter;
  out["noise.background.drop_probability"] = n.drop_probability;
  for (const auto& [key, value] : opt.not_applied) out["noise.not_applied." + key] = value;
  out["noise.chunk_duration"] = opt.chunk_duration;
  out["noise.chunk_events"] = static_cast<int64_t>(opt.chunk_events);
  out["span.t_begin"] = stats.t_begin;
  out["span.t_end"] = stats.t_end;
  out["span.from"] = span_source;
  for (int i = 0; i < 2; ++i) {
    const PostNoiseCameraStats& c = stats.cam[i];
    const std::string cam = camName(i);
    out["stats.events_" + cam] = static_cast<int64_t>(c.events_out);
    out["stats.input_events_" + cam] = static_cast<int64_t>(c.events_in);
    out["stats.input_labels_from_file_" + cam] = c.had_labels;
    for (int l = 0; l < kNumEventLabels; ++l) {
      const std::string name = toString(static_cast<EventLabel>(l));
      out["stats.labels_" + cam + "." + name] = static_cast<int64_t>(c.labels_out[l]);
      out["stats.input_labels_" + cam + "." + name] = static_cast<int64_t>(c.labels_in[l]);
    }
  }
  return out;
}

void PostNoise::checkOutput(const std::string& out_dir) const {
  const Impl& m = *impl_;
  const fs::path in_c = fs::weakly_canonical(fs::absolute(m.in_dir));
  const fs::path out_c = fs::weakly_canonical(fs::absolute(out_dir));
  const auto inside = [](const fs::path& a, const fs::path& b) {  // a strictly below b
    const auto [ib, ia] = std::mismatch(b.begin(), b.end(), a.begin(), a.end());
    return ib == b.end() && ia != a.end();
  };
  if (out_c == in_c) throw std::invalid_argument(out_dir + ": is the input dataset itself");
  if (inside(out_c, in_c))
    throw std::invalid_argument(out_dir + ": lies inside the input dataset " + m.in_dir);
  if (inside(in_c, out_c))
    throw std::invalid_argument(out_dir + ": contains the input dataset " + m.in_dir);
  if (fs::exists(out_dir) && !m.opt.overwrite)
    throw std::invalid_argument(out_dir + ": already exists (pass --overwrite to replace it)");
}

PostNoiseStats PostNoise::run(const std::string& out_dir,
                              const std::function<void(std::size_t)>& progress) {
  Impl& m = *impl_;
  checkOutput(out_dir);

  const std::string partial = out_dir + ".partial";
  fs::remove_all(partial);
  fs::create_directories(partial);
  struct Cleanup {
    std::string dir;
    bool keep = false;
    ~Cleanup() {
      std::error_code ec;
      if (!keep) fs::remove_all(dir, ec);
    }
  } cleanup{partial};

  PostNoiseStats stats;
  stats.t_begin = m.t_begin;
  stats.t_end = m.t_end;
  m.done = 0;
  for (int i = 0; i < 2; ++i) m.processCamera(i, partial, &stats.cam[i], progress);

  // Every other regular file of the input, byte for byte.
  for (const fs::directory_entry& e : fs::directory_iterator(m.in_dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name == "events_left.h5" || name == "events_right.h5" || name == "labels_left.h5" ||
        name == "labels_right.h5" || name == "meta.yaml" || name.ends_with(".partial"))
      continue;
    fs::copy_file(e.path(), fs::path(partial) / name);
  }
  io::writeMetaYaml((fs::path(partial) / "meta.yaml").string(), m.outputMeta(stats));

  if (fs::exists(out_dir)) fs::remove_all(out_dir);  // only with overwrite (checked above)
  fs::rename(partial, out_dir);
  cleanup.keep = true;
  return stats;
}

}  // namespace esvio::sim
