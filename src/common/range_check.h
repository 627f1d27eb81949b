// The allowed values of a setting, declared once beside the struct that
// holds it. Each params struct lists its fields' ranges in a RangeTable: its
// Validate() checks them (the structs are also built without a config, from
// C++ and Python), and the config (config/config.cc) gives its settings the
// same ranges, which check loaded and --set values and which `pathfollow
// config` lists. One message format, one line:
//   "section.key = value: must be in [lo, hi] unit".
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "common/io.h"

namespace pf {

// The largest integer a setting may hold: TOML integers are signed 64-bit,
// so a larger one could be set but its config.toml never read again.
inline constexpr std::uint64_t kMaxConfigInteger = 9223372036854775807ULL;  // 2^63 - 1

// A value as messages quote it: numbers in their shortest exact form
// (1e-300, not 0.000000), strings in quotes.
inline std::string ValueText(double v) { return FormatExact(v); }
inline std::string ValueText(int v) { return std::to_string(v); }
inline std::string ValueText(std::uint64_t v) { return std::to_string(v); }
inline std::string ValueText(bool v) { return v ? "true" : "false"; }
inline std::string ValueText(const std::string& v) { return "\"" + v + "\""; }

// "NAME = VALUE: WHY": a setting's value refused, by its range or by a rule
// between settings.
template <typename T>
std::string ValueError(const std::string& name, const T& v, const std::string& why) {
  return name + " = " + ValueText(v) + ": " + why;
}

// One end of a range of numbers.
struct Bound {
  enum Kind { kUnbounded, kInclusive, kExclusive };
  Kind kind = kUnbounded;
  double value = 0.0;

  bool Admits(double v, bool low) const {
    if (kind == kUnbounded) return true;
    if (kind == kInclusive) return low ? v >= value : v <= value;
    return low ? v > value : v < value;
  }
};

// The values a setting may take: numbers between two bounds (each inclusive,
// exclusive or absent), strings from a list or a registry, or any value of
// the setting's type.
class Range {
 public:
  enum Kind { kUndeclared, kAny, kNumbers, kStrings };

  Range() = default;  // undeclared: refuses every value, so that a missing range shows

  static Range Closed(double lo, double hi) { return Numbers({Bound::kInclusive, lo}, {Bound::kInclusive, hi}); }
  static Range Open(double lo, double hi) { return Numbers({Bound::kExclusive, lo}, {Bound::kExclusive, hi}); }
  static Range OpenLow(double lo, double hi) { return Numbers({Bound::kExclusive, lo}, {Bound::kInclusive, hi}); }
  static Range OpenHigh(double lo, double hi) { return Numbers({Bound::kInclusive, lo}, {Bound::kExclusive, hi}); }
  static Range AtLeast(double lo) { return Numbers({Bound::kInclusive, lo}, {}); }
  static Range Above(double lo) { return Numbers({Bound::kExclusive, lo}, {}); }
  static Range Below(double hi) { return Numbers({}, {Bound::kExclusive, hi}); }
  static Range Numbers(Bound lo, Bound hi) {
    Range r(kNumbers);
    r.lo_ = lo;
    r.hi_ = hi;
    return r;
  }
  // Any value of the setting's type (a number: any finite one).
  static Range Any() { return Range(kAny); }
  static Range OneOf(std::vector<std::string> values) {
    Range r(kStrings);
    r.values_ = std::move(values);
    return r;
  }
  // A name a registry knows, asked when a value is checked: known(name), and
  // list() names them all for messages ("\"a\", \"b\"").
  static Range Registered(bool (*known)(const std::string&), std::string (*list)()) {
    Range r(kStrings);
    r.known_ = known;
    r.list_ = list;
    return r;
  }

  // The unit of the bounds, for messages and listings: "[0, 1] s".
  Range Unit(std::string unit) const {
    Range r = *this;
    r.unit_ = std::move(unit);
    return r;
  }
  // `off` (the feature switched off) is allowed besides the interval.
  Range OrOff(double off) const {
    Range r = *this;
    r.has_off_ = true;
    r.off_ = off;
    return r;
  }
  // Why, appended to messages in parentheses.
  Range Note(std::string note) const {
    Range r = *this;
    r.note_ = std::move(note);
    return r;
  }

  Kind kind() const { return kind_; }
  const Bound& lo() const { return lo_; }
  const Bound& hi() const { return hi_; }
  bool has_off() const { return has_off_; }
  double off() const { return off_; }
  // The allowed strings of OneOf (empty for a registry).
  const std::vector<std::string>& values() const { return values_; }
  const std::string& unit() const { return unit_; }

  // Whether a number is allowed: kAny or kNumbers, finite, within the bounds
  // (or the off value).
  bool Contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (kind_ == kAny) return true;
    if (kind_ != kNumbers) return false;
    return (has_off_ && v == off_) || (lo_.Admits(v, true) && hi_.Admits(v, false));
  }
  bool Contains(const std::string& v) const {
    if (kind_ == kAny) return true;
    if (kind_ != kStrings) return false;
    if (known_) return known_(v);
    for (const std::string& s : values_)
      if (s == v) return true;
    return false;
  }

  // The allowed values as a listing shows them: "[0.001, 1] s", "> 0 m",
  // "0 (off) or [0.5, 30] m/s^2", "\"kinematic\" or \"dynamic\"",
  // "one of \"ddpg\", \"td3\", \"sac\"", "any".
  std::string Text() const { return Describe(false); }

  // "" if the value is allowed, else "NAME = VALUE: must be ...".
  std::string Check(const std::string& name, double v) const { return CheckNumber(name, v, v); }
  std::string Check(const std::string& name, int v) const { return CheckNumber(name, v, v); }
  std::string Check(const std::string& name, std::uint64_t v) const {
    // Compared as a double: exact at the bounds' magnitudes, and monotonic.
    return CheckNumber(name, static_cast<double>(v), v);
  }
  std::string Check(const std::string& name, bool v) const {
    return kind_ == kAny ? "" : ValueError(name, v, Undeclared("true or false"));
  }
  std::string Check(const std::string& name, const std::string& v) const {
    if (Contains(v)) return {};
    if (kind_ != kStrings && kind_ != kAny) return ValueError(name, v, Undeclared("strings"));
    return ValueError(name, v, "must be " + Describe(true) + NoteText());
  }

 private:
  explicit Range(Kind kind) : kind_(kind) {}

  template <typename T>
  std::string CheckNumber(const std::string& name, double v, T shown) const {
    if (Contains(v)) return {};
    if (kind_ != kNumbers && kind_ != kAny) return ValueError(name, shown, Undeclared("numbers"));
    return ValueError(name, shown, "must be " + (kind_ == kAny ? std::string("finite") : Describe(true)) + NoteText());
  }
  std::string Undeclared(const char* what) const {
    return kind_ == kUndeclared ? "no range declared" : std::string("the range declared is not one of ") + what;
  }
  std::string NoteText() const { return note_.empty() ? "" : " (" + note_ + ")"; }
  std::string UnitText() const { return unit_.empty() ? "" : " " + unit_; }

  // The phrase after "must be " (`in_phrase`: "in [0, 1]") or a listing's text.
  std::string Describe(bool in_phrase) const {
    if (kind_ == kUndeclared) return "undeclared";
    if (kind_ == kAny) return "any";
    if (kind_ == kStrings) {
      if (known_) return "one of " + list_();
      std::string out;
      for (std::size_t i = 0; i < values_.size(); ++i)
        out += (i == 0 ? "" : i + 1 == values_.size() ? " or " : ", ") + ("\"" + values_[i] + "\"");
      return out;
    }
    std::string interval;
    if (lo_.kind != Bound::kUnbounded && hi_.kind != Bound::kUnbounded) {
      interval = std::string(in_phrase ? "in " : "") + (lo_.kind == Bound::kInclusive ? "[" : "(") +
                 FormatExact(lo_.value) + ", " + FormatExact(hi_.value) + (hi_.kind == Bound::kInclusive ? "]" : ")");
    } else if (lo_.kind != Bound::kUnbounded) {
      interval = (lo_.kind == Bound::kInclusive ? ">= " : "> ") + FormatExact(lo_.value);
    } else if (hi_.kind != Bound::kUnbounded) {
      interval = (hi_.kind == Bound::kInclusive ? "<= " : "< ") + FormatExact(hi_.value);
    } else {
      interval = "finite";
    }
    return (has_off_ ? FormatExact(off_) + " (off) or " : std::string()) + interval + UnitText();
  }

  Kind kind_ = kUndeclared;
  Bound lo_, hi_;
  bool has_off_ = false;
  double off_ = 0.0;
  std::vector<std::string> values_;
  bool (*known_)(const std::string&) = nullptr;
  std::string (*list_)() = nullptr;
  std::string unit_, note_;
};

// One field of a params struct with its range; `name` as the config names
// the setting ("mpc.horizon"), or its key after a section the caller gives
// (a struct that several sections share).
template <typename S>
struct FieldRange {
  using Member = std::variant<double S::*, int S::*, std::uint64_t S::*, bool S::*, std::string S::*>;
  const char* name;
  Member member;
  Range range;
};

template <typename S>
using RangeTable = std::vector<FieldRange<S>>;

// "" if every field of `s` in `table` is in its range, else the first
// field's message, its name after `prefix`.
template <typename S>
std::string CheckRanges(const S& s, const RangeTable<S>& table, const std::string& prefix = "") {
  for (const FieldRange<S>& f : table) {
    std::string err = std::visit([&](auto member) { return f.range.Check(prefix + f.name, s.*member); }, f.member);
    if (!err.empty()) return err;
  }
  return {};
}

// The range `table` gives `member` (for a field whose range is another's).
template <typename S, typename T>
const Range& RangeOf(const RangeTable<S>& table, T S::*member) {
  for (const FieldRange<S>& f : table)
    if (const auto* m = std::get_if<T S::*>(&f.member); m && *m == member) return f.range;
  throw std::logic_error("RangeOf: a member without a range");
}

}  // namespace pf
