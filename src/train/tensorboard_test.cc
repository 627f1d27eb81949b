#include "train/tensorboard.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "common/io.h"
#include "train/trainer.h"

namespace pf {
namespace {

namespace fs = std::filesystem;

// An independent reader of the format (train/tensorboard.h): its own
// bit-by-bit CRC-32C and its own protobuf decoding, so a mistake in the
// writer's table or encoder is not repeated here.
std::uint32_t SlowCrc32c(const std::string& bytes) {
  std::uint32_t crc = 0xffffffffu;
  for (unsigned char b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0x82f63b78u & (0u - (crc & 1u)));
  }
  return crc ^ 0xffffffffu;
}

std::uint32_t Masked(std::uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xa282ead8u; }

std::uint64_t Le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(s.at(at + i));
  return v;
}

// The records of an event file, checking both CRCs of each.
std::vector<std::string> ReadRecords(const std::string& file_bytes) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at < file_bytes.size()) {
    EXPECT_GE(file_bytes.size() - at, 12u) << "truncated header at " << at;
    const std::uint64_t len = Le(file_bytes, at, 8);
    EXPECT_EQ(Le(file_bytes, at + 8, 4), Masked(SlowCrc32c(file_bytes.substr(at, 8)))) << "length crc at " << at;
    const std::string data = file_bytes.substr(at + 12, len);
    EXPECT_EQ(data.size(), len);
    EXPECT_EQ(Le(file_bytes, at + 12 + len, 4), Masked(SlowCrc32c(data))) << "data crc at " << at;
    out.push_back(data);
    at += 12 + len + 4;
  }
  return out;
}

struct Event {
  double wall_time = 0;
  std::int64_t step = 0;
  std::string file_version;
  std::vector<std::pair<std::string, float>> values;
};

std::uint64_t ReadVarint(const std::string& s, std::size_t* at) {
  std::uint64_t v = 0;
  for (int shift = 0;; shift += 7) {
    const unsigned char b = static_cast<unsigned char>(s.at((*at)++));
    v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
    if (!(b & 0x80)) return v;
  }
}

// Calls f(field, wire_type, at, len) per field of message `s`; `len` is the
// payload's size (varint: 0, *at past it).
template <typename F>
void Fields(const std::string& s, F f) {
  std::size_t at = 0;
  while (at < s.size()) {
    const std::uint64_t key = ReadVarint(s, &at);
    const int field = static_cast<int>(key >> 3), type = static_cast<int>(key & 7);
    if (type == 0) {
      const std::uint64_t v = ReadVarint(s, &at);
      f(field, type, s, v);
    } else if (type == 1) {
      f(field, type, s.substr(at, 8), 0);
      at += 8;
    } else if (type == 5) {
      f(field, type, s.substr(at, 4), 0);
      at += 4;
    } else if (type == 2) {
      const std::uint64_t len = ReadVarint(s, &at);
      f(field, type, s.substr(at, len), 0);
      at += len;
    } else {
      ADD_FAILURE() << "wire type " << type;
      return;
    }
  }
}

Event DecodeEvent(const std::string& data) {
  Event e;
  Fields(data, [&](int field, int type, const std::string& p, std::uint64_t v) {
    if (field == 1 && type == 1) std::memcpy(&e.wall_time, p.data(), 8);
    else if (field == 2 && type == 0) e.step = static_cast<std::int64_t>(v);
    else if (field == 3 && type == 2) e.file_version = p;
    else if (field == 5 && type == 2)
      Fields(p, [&](int sf, int st, const std::string& value, std::uint64_t) {
        ASSERT_TRUE(sf == 1 && st == 2);
        std::pair<std::string, float> tv;
        Fields(value, [&](int vf, int vt, const std::string& q, std::uint64_t) {
          if (vf == 1 && vt == 2) tv.first = q;
          else if (vf == 2 && vt == 5) std::memcpy(&tv.second, q.data(), 4);
          else ADD_FAILURE() << "Value field " << vf;
        });
        e.values.push_back(tv);
      });
    else ADD_FAILURE() << "Event field " << field << " type " << type;
  });
  return e;
}

std::vector<std::string> EventFiles(const std::string& dir) {
  std::vector<std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().rfind("events.out.tfevents.", 0) == 0) files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<Event> ReadEvents(const std::string& file) {
  std::vector<Event> events;
  for (const std::string& r : ReadRecords(ReadFile(file))) events.push_back(DecodeEvent(r));
  return events;
}

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/tensorboard_" + name;
  fs::remove_all(d);
  return d;
}

TEST(Crc32c, KnownValues) {
  EXPECT_EQ(Crc32c("123456789"), 0xe3069283u);  // the CRC catalogue's check value
  EXPECT_EQ(Crc32c(""), 0u);
  EXPECT_EQ(Crc32c(std::string(32, '\0')), 0x8a9136aau);  // RFC 3720, B.4
  EXPECT_EQ(Crc32c("56789", Crc32c("1234")), 0xe3069283u);
  EXPECT_EQ(MaskCrc(0), 0xa282ead8u);
}

TEST(EventFile, RoundTripsThroughAnIndependentReader) {
  const std::string dir = Dir("roundtrip");
  std::string file;
  {
    EventFileWriter w(dir);
    file = w.file();
    w.Add(0, {{"a/x", 1.5f}});
    w.Add(1234567890123LL, {{"rollout/ep_rew_mean", -3.25f}, {"time/fps", 1e6f}});
    // Written at once: a reader sees the record before the writer closes.
    const std::vector<Event> live = ReadEvents(file);
    ASSERT_EQ(live.size(), 3u);
  }
  EXPECT_EQ(fs::path(file).filename().string().rfind("events.out.tfevents.", 0), 0u) << file;
  const std::vector<Event> ev = ReadEvents(file);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[0].file_version, "brain.Event:2");
  EXPECT_TRUE(ev[0].values.empty());
  EXPECT_GT(ev[0].wall_time, 1.6e9);
  EXPECT_EQ(ev[1].step, 0);
  ASSERT_EQ(ev[1].values.size(), 1u);
  EXPECT_EQ(ev[1].values[0].first, "a/x");
  EXPECT_EQ(ev[1].values[0].second, 1.5f);
  EXPECT_EQ(ev[2].step, 1234567890123LL);
  ASSERT_EQ(ev[2].values.size(), 2u);
  EXPECT_EQ(ev[2].values[0].first, "rollout/ep_rew_mean");
  EXPECT_EQ(ev[2].values[0].second, -3.25f);
  EXPECT_EQ(ev[2].values[1].second, 1e6f);
  EXPECT_GE(ev[2].wall_time, ev[0].wall_time);
}

TEST(EventFile, ADamagedRecordFailsTheReadersCrc) {
  std::string r = TfRecord(ScalarsEvent(1.0, 5, {{"x", 2.0f}}));
  EXPECT_EQ(ReadRecords(r).size(), 1u);
  r[r.size() - 6] ^= 1;  // a bit of the data
  EXPECT_NONFATAL_FAILURE(ReadRecords(r), "data crc");
}

TEST(EventFile, NeverReplacesAFileAndNamesWhatFails) {
  const std::string dir = Dir("two");
  EventFileWriter a(dir), b(dir);  // the same second and process: a new name
  EXPECT_NE(a.file(), b.file());
  EXPECT_EQ(EventFiles(dir).size(), 2u);
  WriteFileAtomic(dir + "/plain", "x");
  try {
    EventFileWriter c(dir + "/plain");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/plain"), std::string::npos) << e.what();
  }
}

Config SmallRun() {
  Config c;
  c.train.epochs = 2;
  c.train.episodes_per_epoch = 5;
  c.train.initial_explore_episodes = 3;
  c.train.learning_starts = 64;
  c.train.checkpoint_every = 4;
  c.train.seed = 5;
  c.train.validate_every = 4;
  c.train.validation_tracks = 2;
  return c;
}

// progress.csv's rows as maps column -> value.
std::vector<std::map<std::string, std::string>> CsvRows(const std::string& file) {
  std::istringstream in(ReadFile(file));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::istringstream h(line);
  for (std::string c; std::getline(h, c, ',');) header.push_back(c);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::istringstream cells(line);
    std::size_t i = 0;
    for (std::string c; std::getline(cells, c, ',') && i < header.size(); ++i) row[header[i]] = c;
    rows.push_back(row);
  }
  return rows;
}

// A CSV cell as the writer turns it into a float (via double).
float F(const std::string& cell) { return static_cast<float>(std::stod(cell)); }

float Value(const Event& e, const std::string& tag) {
  for (const auto& [t, v] : e.values)
    if (t == tag) return v;
  ADD_FAILURE() << "no " << tag << " at step " << e.step;
  return NAN;
}

TEST(TensorBoardLog, ATrainingsEventsHoldItsProgressAndValidations) {
  Config cfg = SmallRun();
  TrainOptions opts;
  opts.run_dir = Dir("run");
  opts.progress_line = false;
  EXPECT_TRUE(EventFiles(opts.run_dir + "/tensorboard").empty());
  cfg.train.tensorboard = false;
  opts.stop_after_episodes = 1;
  Train(cfg, opts);
  EXPECT_TRUE(EventFiles(opts.run_dir + "/tensorboard").empty()) << "off by default";
  fs::remove_all(opts.run_dir);

  cfg.train.tensorboard = true;
  opts.stop_after_episodes = 6;
  Train(cfg, opts);
  opts.resume = true;
  opts.stop_after_episodes = -1;
  ASSERT_TRUE(Train(cfg, opts).finished);
  const std::vector<std::string> files = EventFiles(opts.run_dir + "/tensorboard");
  ASSERT_EQ(files.size(), 2u) << "a resumed run adds a file";

  // The first process checkpoints as it stops after 6 episodes, so the two
  // files hold episodes 0-5 and 6-9.
  std::map<std::int64_t, Event> episodes;
  std::vector<Event> validations;
  for (const std::string& f : files) {
    const std::vector<Event> ev = ReadEvents(f);
    ASSERT_FALSE(ev.empty());
    EXPECT_EQ(ev[0].file_version, "brain.Event:2");
    for (std::size_t i = 1; i < ev.size(); ++i) {
      const bool validation = !ev[i].values.empty() && ev[i].values[0].first.rfind("eval/", 0) == 0;
      if (validation) validations.push_back(ev[i]);
      else episodes[ev[i].step] = ev[i];
    }
  }
  const auto rows = CsvRows(opts.run_dir + "/progress.csv");
  ASSERT_EQ(rows.size(), 10u);
  ASSERT_EQ(episodes.size(), 10u);
  double return_sum = 0;
  int n = 0;
  for (const auto& row : rows) {
    const std::int64_t step = std::stoll(row.at("total_steps"));
    ASSERT_TRUE(episodes.count(step)) << step;
    const Event& e = episodes.at(step);
    EXPECT_EQ(Value(e, "time/total_timesteps"), static_cast<float>(step));
    EXPECT_EQ(Value(e, "episode/return"), F(row.at("return")));
    EXPECT_EQ(Value(e, "episode/avg_cte"), F(row.at("avg_cte")));
    EXPECT_EQ(Value(e, "train/critic_loss"), F(row.at("critic_loss")));
    EXPECT_EQ(Value(e, "train/actor_loss"), F(row.at("actor_loss")));
    EXPECT_EQ(Value(e, "train/learning_rate"), F(row.at("actor_lr")));
    EXPECT_EQ(Value(e, "episode/steps_per_s"), F(row.at("steps_per_s")));
    EXPECT_GT(Value(e, "time/fps"), 0.0f);
    return_sum += std::stod(row.at("return"));
    ++n;
    if (n <= 6) {  // the first process's window: its own episodes 0..n-1
      EXPECT_NEAR(Value(e, "rollout/ep_rew_mean"), return_sum / n, 1e-3 * (1 + std::abs(return_sum / n)));
    }
  }
  // Validations after episodes 4, 8 and the last (10).
  const auto vrows = CsvRows(opts.run_dir + "/validation.csv");
  ASSERT_EQ(vrows.size(), 3u);
  ASSERT_EQ(validations.size(), 3u);
  for (std::size_t i = 0; i < vrows.size(); ++i) {
    EXPECT_EQ(Value(validations[i], "eval/avg_cte"), F(vrows[i].at("avg_cte")));
    EXPECT_EQ(Value(validations[i], "eval/completed"), F(vrows[i].at("tracks_completed")));
    EXPECT_EQ(Value(validations[i], "eval/reward_per_step"), F(vrows[i].at("reward_per_step")));
    Value(validations[i], "eval/mean_reward");
  }
}

}  // namespace
}  // namespace pf
