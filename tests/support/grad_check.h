// Test support: central finite differences for gradient checks (double).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

namespace pf::nn::testing {

// For each element i of data[0..size): compares analytic[i] with
// (f(data_i + h) - f(data_i - h)) / 2h, where f() evaluates the scalar loss
// at the current data. Fails (gtest) if |a - n| > tol * max(1, |a|, |n|).
// `stride` > 1 checks every stride-th element only.
template <typename F>
void ExpectGradient(F&& f, double* data, const double* analytic, std::size_t size, const std::string& what,
                    double tol = 1e-6, std::size_t stride = 1, double h = 1e-6) {
  double worst = 0.0;
  for (std::size_t i = 0; i < size; i += stride) {
    const double saved = data[i];
    data[i] = saved + h;
    const double fp = f();
    data[i] = saved - h;
    const double fm = f();
    data[i] = saved;
    const double numeric = (fp - fm) / (2 * h);
    const double err = std::abs(numeric - analytic[i]) / std::max({1.0, std::abs(numeric), std::abs(analytic[i])});
    worst = std::max(worst, err);
    if (err > tol) {
      ADD_FAILURE() << what << "[" << i << "]: analytic " << analytic[i] << " numeric " << numeric;
      return;
    }
  }
  SUCCEED() << what << ": worst relative error " << worst;
}

}  // namespace pf::nn::testing
