// The observers of a training run (TrainOptions::observers, train/trainer.h):
// what progress.csv, the TensorBoard event files and Python's
// train(callback=...) are fed from, one code path.
//
// Observers are called on the training thread, in order, after each
// episode's row is made and after each validation's row; they never change
// the run's numbers. An observer that returns false asks the run to stop
// after the current episode with a checkpoint, as Ctrl-C does.
#pragma once

#include <string>
#include <vector>

namespace pf {

// One row of progress.csv or validation.csv: the column names and the
// values as the CSV holds them (plus, after the CSV's columns, values an
// observer may use that the CSV does not hold; see csv_columns).
struct LogRow {
  std::vector<std::string> names;
  std::vector<std::string> values;
  std::size_t csv_columns = 0;  // names[0 .. csv_columns) are the CSV's columns

  void Add(std::string name, std::string value) {
    names.push_back(std::move(name));
    values.push_back(std::move(value));
  }
  // The value of column `name`, or nullptr if there is none.
  const std::string* Find(const std::string& name) const;
  // The value of column `name` as a number; NaN if absent or not a number.
  double Number(const std::string& name) const;
  // "a,b,c\n" of the CSV's columns: the header (names) or the row (values).
  std::string CsvHeader() const;
  std::string CsvLine() const;
};

// What an observer is told when the run starts (or resumes) in this process.
struct TrainStart {
  std::string run_dir;
  bool resumed = false;
  long total_steps = 0;    // the run's steps before this process
  int next_episode = 0;    // the first episode this process drives
  int total_episodes = 0;  // of the whole schedule
};

class TrainObserver {
 public:
  virtual ~TrainObserver() = default;
  // Before this process's first episode.
  virtual void OnStart(const TrainStart&) {}
  // After each episode: its progress.csv row.
  virtual bool OnEpisode(const LogRow& row) = 0;
  // After each validation: its validation.csv row, plus "mean_return" (the
  // mean undiscounted return over the validation tracks).
  virtual bool OnValidation(const LogRow&) { return true; }
  // After each checkpoint has been written.
  virtual void OnCheckpoint() {}
};

}  // namespace pf
