#include "control/obs_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/json_strict.h"

namespace pf {

namespace {

// Nearest-rank quantile of sorted values: the value at index floor(q (n - 1)).
double Quantile(const std::vector<double>& sorted, double q) {
  const auto i = static_cast<std::size_t>(std::floor(q * static_cast<double>(sorted.size() - 1)));
  return sorted[i];
}

}  // namespace

ObsStats ComputeObsStats(std::size_t count, const std::function<void(std::size_t, Observation*)>& get,
                         const std::string& source) {
  if (count < 1) throw Error("observation statistics: no observations");
  ObsStats s;
  s.source = source;
  s.count = static_cast<long>(count);
  s.min.fill(std::numeric_limits<double>::infinity());
  s.max.fill(-std::numeric_limits<double>::infinity());
  Observation x{};
  // Two passes for the moments (mean, then squared deviations), which stays
  // accurate where a one-pass sum of squares would cancel.
  std::array<double, kObsSize> sum{};
  for (std::size_t n = 0; n < count; ++n) {
    get(n, &x);
    for (int i = 0; i < kObsSize; ++i) {
      if (!std::isfinite(x[i]))
        throw Error("observation statistics: observation " + std::to_string(n) + " feature " +
                    std::to_string(i) + " is not finite");
      sum[i] += x[i];
      s.min[i] = std::min(s.min[i], x[i]);
      s.max[i] = std::max(s.max[i], x[i]);
    }
  }
  const double inv = 1.0 / static_cast<double>(count);
  // The rounded mean of equal values may leave [min, max] by an ulp.
  for (int i = 0; i < kObsSize; ++i) s.mean[i] = std::clamp(sum[i] * inv, s.min[i], s.max[i]);
  std::array<double, kObsSize> sq{};
  for (std::size_t n = 0; n < count; ++n) {
    get(n, &x);
    for (int i = 0; i < kObsSize; ++i) sq[i] += (x[i] - s.mean[i]) * (x[i] - s.mean[i]);
  }
  for (int i = 0; i < kObsSize; ++i) s.stddev[i] = std::sqrt(sq[i] * inv);
  std::vector<double> d(count);
  for (std::size_t n = 0; n < count; ++n) {
    get(n, &x);
    d[n] = ObsDistance(s, x);
  }
  std::sort(d.begin(), d.end());
  s.distance_p99 = Quantile(d, 0.99);
  s.distance_p999 = Quantile(d, 0.999);
  s.distance_max = d.back();
  return s;
}

double ObsDistance(const ObsStats& s, const Observation& x) {
  double sum = 0.0;
  for (int i = 0; i < kObsSize; ++i) {
    const double z = (x[i] - s.mean[i]) / std::max(s.stddev[i], kMinStd);
    sum += z * z;
  }
  return std::sqrt(sum / kObsSize);
}

int FirstFeatureOutside(const ObsStats& s, const Observation& x, double margin) {
  for (int i = 0; i < kObsSize; ++i) {
    const double room = margin * (s.max[i] - s.min[i]);
    if (!(x[i] >= s.min[i] - room && x[i] <= s.max[i] + room)) return i;  // a NaN is outside
  }
  return -1;
}

std::string ObsFeatureName(int i) {
  if (i >= ObsIndex::kPositionBegin && i < ObsIndex::kPositionEnd) {
    const int k = (i - ObsIndex::kPositionBegin) / 2;
    return "waypoint " + std::to_string(k + 1) + (i == ObsIndex::Forward(k) ? " forward [m]" : " left [m]");
  }
  if (i >= ObsIndex::kSpeedErrorBegin && i < ObsIndex::kSpeedErrorEnd)
    return "v - v_ref of waypoint " + std::to_string(i - ObsIndex::kSpeedErrorBegin + 1) + " [m/s]";
  if (i == ObsIndex::kSpeed) return "v [m/s]";
  if (i == ObsIndex::kSteer) return "delta [rad]";
  return "feature " + std::to_string(i);
}

std::string ObsStatsToJson(const ObsStats& s) {
  nlohmann::ordered_json j;
  j["source"] = s.source;
  j["count"] = s.count;
  j["min"] = s.min;
  j["max"] = s.max;
  j["mean"] = s.mean;
  j["std"] = s.stddev;
  j["distance"] = {{"p99", s.distance_p99}, {"p999", s.distance_p999}, {"max", s.distance_max}};
  return j.dump();
}

namespace {

void ReadFeatures(const nlohmann::json& j, const char* key, const std::string& at, Observation* out) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != static_cast<std::size_t>(kObsSize))
    throw Error(at + ": '" + key + "' must be an array of " + std::to_string(kObsSize) + " numbers");
  for (int i = 0; i < kObsSize; ++i) {
    const nlohmann::json& v = j[key][static_cast<std::size_t>(i)];
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw Error(at + ": '" + key + "[" + std::to_string(i) + "]' = " + v.dump() + " is not a finite number");
    (*out)[i] = v.get<double>();
  }
}

}  // namespace

ObsStats ParseObsStats(const std::string& json, const std::string& where) {
  const nlohmann::json j = ParseJsonStrict(json, where);
  if (!j.is_object()) throw Error(where + ": not a JSON object");
  static const std::set<std::string> kKeys = {"source", "count", "min", "max", "mean", "std", "distance"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!kKeys.count(it.key())) throw Error(where + ": unknown key '" + it.key() + "'");
  ObsStats s;
  if (!j.contains("source") || !j["source"].is_string()) throw Error(where + ": 'source' is missing or not a string");
  s.source = j["source"].get<std::string>();
  s.count = static_cast<long>(JsonInt(j, "count", 1, std::int64_t{1} << 40, where, "count"));
  ReadFeatures(j, "min", where, &s.min);
  ReadFeatures(j, "max", where, &s.max);
  ReadFeatures(j, "mean", where, &s.mean);
  ReadFeatures(j, "std", where, &s.stddev);
  for (int i = 0; i < kObsSize; ++i) {
    const std::string f = "feature " + std::to_string(i) + " (" + ObsFeatureName(i) + ")";
    if (!(s.min[i] <= s.mean[i] && s.mean[i] <= s.max[i]))
      throw Error(where + ": " + f + ": mean " + std::to_string(s.mean[i]) + " is not within [min, max] = [" +
                  std::to_string(s.min[i]) + ", " + std::to_string(s.max[i]) + "]");
    if (s.stddev[i] < 0.0) throw Error(where + ": " + f + ": std " + std::to_string(s.stddev[i]) + " is negative");
  }
  if (!j.contains("distance") || !j["distance"].is_object())
    throw Error(where + ": 'distance' is missing or not an object");
  const nlohmann::json& d = j["distance"];
  for (auto it = d.begin(); it != d.end(); ++it)
    if (it.key() != "p99" && it.key() != "p999" && it.key() != "max")
      throw Error(where + ": unknown key 'distance." + it.key() + "'");
  s.distance_p99 = JsonFinite(d, "p99", where, "distance.p99");
  s.distance_p999 = JsonFinite(d, "p999", where, "distance.p999");
  s.distance_max = JsonFinite(d, "max", where, "distance.max");
  if (!(0.0 <= s.distance_p99 && s.distance_p99 <= s.distance_p999 && s.distance_p999 <= s.distance_max))
    throw Error(where + ": 'distance' must satisfy 0 <= p99 <= p999 <= max");
  return s;
}

}  // namespace pf
