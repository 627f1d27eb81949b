#include "common/arithmetic.h"
#include "common/json_strict.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#ifndef PATHFOLLOW_ISA_NAME
#define PATHFOLLOW_ISA_NAME "unknown"
#endif

namespace pf {

namespace {

// FNV-1a, 64 bits, over raw bytes.
class Hash {
 public:
  void Bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * 0x100000001b3ull;
  }
  template <typename Derived>
  void Eigen(const Eigen::DenseBase<Derived>& m) {
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        const typename Derived::Scalar v = m(i, j);
        Bytes(&v, sizeof v);
      }
  }
  void Text(const std::string& s) { Bytes(s.data(), s.size()); }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

// Inputs the compiler cannot fold at compile time (it would evaluate libm
// calls on constants with its own, correctly rounded arithmetic).
volatile std::uint64_t g_seed = 0x9e3779b97f4a7c15ull;

class Inputs {
 public:
  Inputs() : s_(g_seed) {}
  double Next() {  // uniform in [-1, 1)
    s_ = s_ * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s_ >> 11) * 0x1.0p-52 - 1.0;
  }
  template <typename M>
  void Fill(M& m) {
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i) m(i, j) = static_cast<typename M::Scalar>(Next());
  }

 private:
  std::uint64_t s_;
};

// a * b + c as the compiler compiles it in this build: one fused
// multiply-add where the ISA has FMA, a rounded product and a sum where not.
__attribute__((noinline)) double MulAdd(double a, double b, double c) { return a * b + c; }
__attribute__((noinline)) float MulAddF(float a, float b, float c) { return a * b + c; }

// The networks' products: weights [out, in] row-major times activations
// [features, batch] column-major, the gradients' transposes, one sample
// (a matrix-vector product) and a batch.
template <typename T>
void NetworkProducts(Inputs& in, Hash& h) {
  using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  const int shapes[][2] = {{128, 77}, {128, 79}, {128, 128}, {128, 130}, {2, 128}, {1, 128}, {400, 300}};
  for (const auto& s : shapes) {
    RowMat w(s[0], s[1]);
    in.Fill(w);
    for (int batch : {1, 64}) {
      Mat x(s[1], batch), dy(s[0], batch);
      in.Fill(x);
      in.Fill(dy);
      Mat y(s[0], batch), dx(s[1], batch);
      RowMat dw(s[0], s[1]);
      y.noalias() = w * x;
      dx.noalias() = w.transpose() * dy;
      dw.noalias() = dy * x.transpose();
      h.Eigen(y);
      h.Eigen(dx);
      h.Eigen(dw);
      h.Eigen(dy.rowwise().sum());
      h.Eigen((y.array() - y.rowwise().mean().replicate(1, batch).array()).square().rowwise().sum());
    }
  }
  Eigen::Array<T, Eigen::Dynamic, 1> a(257);
  in.Fill(a);
  h.Eigen(a.tanh());
  h.Eigen(a.exp());
  h.Eigen((a.abs() + T(1e-3)).log());
  h.Eigen((a.abs() + T(1e-3)).sqrt().inverse());
  h.Eigen(a.square() * T(0.5) + a);
}

// The MPC's small fixed-size algebra.
void SmallAlgebra(Inputs& in, Hash& h) {
  Eigen::Matrix<double, 6, 6> a;
  Eigen::Matrix<double, 6, 2> b;
  Eigen::Matrix<double, 4, 4> c;
  in.Fill(a);
  in.Fill(b);
  in.Fill(c);
  const Eigen::Matrix<double, 6, 6> spd = a * a.transpose() + Eigen::Matrix<double, 6, 6>::Identity();
  h.Eigen(a * b);
  h.Eigen(b.transpose() * spd * b);
  h.Eigen(c * c);
  h.Eigen(spd.ldlt().solve(b));
  h.Eigen(spd.llt().solve(b));
}

void MathLibrary(Inputs& in, Hash& h) {
  for (int i = 0; i < 128; ++i) {
    const double x = 4.0 * in.Next(), y = 3.0 * in.Next(), u = 0.999 * in.Next();
    const double v[] = {std::sin(x),   std::cos(x),   std::tan(x),   std::atan(x),  std::atan2(y, x),
                        std::hypot(x, y), std::exp(x), std::log(std::abs(x) + 1e-3), std::pow(std::abs(x) + 0.5, y),
                        std::sqrt(std::abs(x)), std::expm1(u), std::log1p(u), std::asin(u), std::acos(u),
                        std::sinh(x),  std::cosh(x),  std::tanh(x),  std::cbrt(x),  std::fmod(x, 0.7),
                        MulAdd(x, y, u)};
    h.Bytes(v, sizeof v);
    const float f = static_cast<float>(x), g = static_cast<float>(y);
    const float w[] = {std::sin(f), std::cos(f), std::exp(f), std::log(std::abs(f) + 1e-3f), std::tanh(f),
                       std::sqrt(std::abs(f)), MulAddF(f, g, static_cast<float>(u))};
    h.Bytes(w, sizeof w);
  }
}

std::string CompilerName() {
#if defined(__clang__)
  return std::string("Clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("GCC ") + __VERSION__;
#else
  return "unknown compiler";
#endif
}

std::string EigenVersion() {
  return std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
         std::to_string(EIGEN_MINOR_VERSION);
}

// The widest vector extensions the code was compiled for.
std::string IsaExtensions() {
  std::string s;
  auto add = [&](const char* name) { s += s.empty() ? name : std::string(", ") + name; };
#if defined(__AVX512F__)
  add("AVX-512");
#endif
#if defined(__AVX2__)
  add("AVX2");
#elif defined(__AVX__)
  add("AVX");
#elif defined(__SSE4_2__)
  add("SSE4.2");
#elif defined(__SSE2__)
  add("SSE2");
#endif
#if defined(__FMA__)
  add("FMA");
#endif
  return s;
}

BuildArithmetic Compute() {
  BuildArithmetic a;
  a.isa = PATHFOLLOW_ISA_NAME;
  a.compiler = CompilerName();
  a.eigen = EigenVersion();
  a.simd = Eigen::SimdInstructionSetsInUse();
  a.extensions = IsaExtensions();
  Hash h;
  h.Text(a.compiler);
  h.Text(a.eigen);
  Inputs in;
  NetworkProducts<float>(in, h);
  NetworkProducts<double>(in, h);
  SmallAlgebra(in, h);
  MathLibrary(in, h);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h.value()));
  a.fingerprint = hex;
  return a;
}

}  // namespace

const BuildArithmetic& ThisBuildArithmetic() {
  static const BuildArithmetic a = Compute();
  return a;
}

std::string ArithmeticLine(const BuildArithmetic& a) {
  const std::string isa = a.extensions.empty() ? a.isa : a.isa + " (" + a.extensions + ")";
  return isa + ", " + a.compiler + ", Eigen " + a.eigen + ", fingerprint " + a.fingerprint;
}

std::string ArithmeticJson(const BuildArithmetic& a) {
  nlohmann::ordered_json j;
  j["isa"] = a.isa;
  j["compiler"] = a.compiler;
  j["eigen"] = a.eigen;
  j["simd"] = a.simd;
  j["fingerprint"] = a.fingerprint;
  return DumpJson(j);
}

std::optional<BuildArithmetic> RecordedArithmetic(const std::string& results_json) {
  const nlohmann::json j = nlohmann::json::parse(results_json, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("arithmetic") || !j["arithmetic"].is_object()) return std::nullopt;
  const nlohmann::json& r = j["arithmetic"];
  auto text = [&](const char* key) {
    const auto it = r.find(key);
    return it != r.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  BuildArithmetic a;
  a.isa = text("isa");
  a.compiler = text("compiler");
  a.eigen = text("eigen");
  a.simd = text("simd");
  a.fingerprint = text("fingerprint");
  if (a.fingerprint.empty()) return std::nullopt;
  return a;
}

// Compiled for the baseline x86-64 instruction set, so that it runs on any
// x86-64 CPU and can say what is missing before code that needs it runs.
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("arch=x86-64"), noinline)) static void Need(int has, const char* name, char* missing,
                                                                    std::size_t size) {
  if (has) return;
  if (missing[0] != '\0') std::strncat(missing, ", ", size - std::strlen(missing) - 1);
  std::strncat(missing, name, size - std::strlen(missing) - 1);
}

__attribute__((target("arch=x86-64"), noinline)) static void CheckCpu(char* missing, std::size_t size) {
  missing[0] = '\0';
  __builtin_cpu_init();
#define need(has, name) Need(has, name, missing, size)
#if defined(__SSE3__)
  need(__builtin_cpu_supports("sse3"), "SSE3");
#endif
#if defined(__SSSE3__)
  need(__builtin_cpu_supports("ssse3"), "SSSE3");
#endif
#if defined(__SSE4_1__)
  need(__builtin_cpu_supports("sse4.1"), "SSE4.1");
#endif
#if defined(__SSE4_2__)
  need(__builtin_cpu_supports("sse4.2"), "SSE4.2");
#endif
#if defined(__POPCNT__)
  need(__builtin_cpu_supports("popcnt"), "POPCNT");
#endif
#if defined(__AVX__)
  need(__builtin_cpu_supports("avx"), "AVX");
#endif
#if defined(__AVX2__)
  need(__builtin_cpu_supports("avx2"), "AVX2");
#endif
#if defined(__FMA__)
  need(__builtin_cpu_supports("fma"), "FMA");
#endif
#if defined(__BMI__)
  need(__builtin_cpu_supports("bmi"), "BMI1");
#endif
#if defined(__BMI2__)
  need(__builtin_cpu_supports("bmi2"), "BMI2");
#endif
#if defined(__AVX512F__)
  need(__builtin_cpu_supports("avx512f"), "AVX512F");
#endif
#if defined(__AVX512VL__)
  need(__builtin_cpu_supports("avx512vl"), "AVX512VL");
#endif
#if defined(__AVX512BW__)
  need(__builtin_cpu_supports("avx512bw"), "AVX512BW");
#endif
#if defined(__AVX512DQ__)
  need(__builtin_cpu_supports("avx512dq"), "AVX512DQ");
#endif
#undef need
}
#endif

std::string CpuSupportError() {
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
  char missing[256];
  CheckCpu(missing, sizeof missing);
  if (missing[0] == '\0') return "";
  return std::string("this build of pathfollow is compiled for ") + PATHFOLLOW_ISA_NAME +
         " and this CPU lacks " + missing +
         ": rebuild with -DPATHFOLLOW_ISA=x86-64-v2 (or x86-64 for any x86-64 CPU; README, \"Building\")";
#else
  return "";
#endif
}

}  // namespace pf
