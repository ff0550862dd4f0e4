// Speed of the HOSM differentiators (docs/conventions.md §3, Levant 2003 Eqs. 18–22) over a whole
// record: the docs/conventions.md §4 reference θ channel (paper gyroscope, multisine, 10 s at 3 kHz =
// 30 001 samples, noise 1σ = 1e-6 rad, seed 1), L automatic (3 × the estimated bound).
// items_per_second = samples per second (per channel, one core). Target ≥ 2e7 at order 3.
//
//   BM_DifferentiatorStep/levant/order:<n>/<euler|taylor>
//       the templated hot loop LevantDifferentiator<n>::Update over the record, z0, z1,
//       z2 stored per sample (what DifferentiateRecording keeps), n = 1 … 7
//   BM_DifferentiatorStep/filtering/order:<n>/nf:2/<euler|taylor>
//       FilteringDifferentiator<n, 2>::Update (Levant & Livne 2020), n = 1 … 5
//   BM_DifferentiatorStepTwoChannels/levant/order:<n>/taylor
//       θ and ψ through two instances in the same loop: the two dependency chains
//       overlap (items = 2 × samples)
//   BM_FractionalPower/<method>/n:<n>
//       the fractional powers |e|^{j/(n+1)}, j = 1 … n, alone, on 30 001 independent
//       |e| (throughput) and chained (each input depends on the previous result:
//       latency, as inside the differentiator, where e_{k+1} depends on z(k+1))
//   BM_Differentiate/<name>/order:<n>[/<mode>]
//       the runtime interface MakeDifferentiator(options)->Differentiate on one channel:
//       the step plus automatic L, convergence detection and the output vectors
//   BM_Differentiate/levant/order:5/L:<auto-unrefined|fixed>, BM_AutomaticLipschitz
//       the same without the refinement of L, with L given, and the automatic L alone
//   BM_DifferentiateRecording/order:<n>
//       DifferentiateRecording: both channels into a DifferentiatedDataset
//   BM_ChooseHosmOrder, BM_DifferentiateRecording/order:0 (automatic)
//       the automatic order's choice alone (ChooseHosmOrder on θ and ψ: the derivative
//       bounds of orders 3 … 6) and DifferentiateRecording with it; target: the choice
//       ≤ 20 % of DifferentiateRecording at the chosen order
//   BM_DifferentiateRecording/order:-1 (order best, BestOrder)
//       the ten candidates, the tuned RTS reference and the winner again (not in the
//       smoke run)
//   BM_DifferentiateRecording/auto
//       the default of `hosmid differentiate` (differentiator auto): per channel
//       ChooseHosmOrder's floor test, TuneRtsSmoother, TuneKalmanFilter; target: no slower
//       than the previous default (order:0) — the choice is what costs, the chosen filter
//       itself is BM_KalmanFilterAtRatio
//   BM_TuneRtsSmoother, BM_TuneKalmanFilter, BM_KalmanFilterAtRatio
//       one channel: the smoother's held-out tuning (24 half-record passes, the winner
//       on the whole record), the filter's (the former and 28 filter passes), one filter
//       pass at a fixed setting (what a user who gives the setting pays)
//   BM_DifferentiatorScaling/<N>
//       levant order 5 (the default) through the runtime interface on N = 1e3 … 1e6
//       samples, complexity fit O(N)
//
// What bounds the step: every update starts from e = z0 − f and z0 is the previous
// update's result, so the samples form one serial dependency chain; its length is the
// fractional power r = |e|^{1/(n+1)} (two dependent square roots at n = 3) plus the
// products r^j and the multiply-adds of the correction. The BM_FractionalPower/chained
// figures give the root's share of that chain. Smoke mode (bench/support.h) keeps
// orders 3 and 5 and N ∈ {1e3, 1e4}.

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench/support.h"
#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/filtering_differentiator.h"
#include "core/kalman_tuning.h"
#include "core/levant_differentiator.h"
#include "core/order_selection.h"
#include "solvers/simulator.h"

namespace hosmid::bench {
namespace {

constexpr double kReferenceSigmaRad = 1e-6;

const Recording& ReferenceRecording() {
  return ReferenceSimulation(kDurationS, kReferenceSigmaRad).recording;
}

// Scaling benchmarks: up to 1e6 samples.
constexpr std::int64_t kLongestRecord = 1'000'000;

std::string Name(Discretization d) { return std::string(ToString(d)); }

// Output columns kept per sample, like DerivativeEstimates (value, first, second).
struct Outputs {
  explicit Outputs(std::size_t n) : value(n), first(n), second(n) {}
  std::vector<double> value, first, second;
};

template <typename Differentiator>
void StoreState(const Differentiator& d, std::size_t k, Outputs* out) {
  constexpr int kOrder = Differentiator::kOrder;
  out->value[k] = d.derivative(0);
  out->first[k] = d.derivative(1);
  if constexpr (kOrder >= 2) out->second[k] = d.derivative(2);
}

// Times the step of `d` over the whole record f, storing every state (what a user of
// the estimates pays); items = samples, ns_per_sample = the step's cost.
template <typename Hosm>
void TimeWholeRecord(benchmark::State& state, Hosm& d, const std::vector<double>& f, double tau) {
  Outputs out(f.size());
  for (auto _ : state) {
    d.Reset(f[0]);
    for (std::size_t k = 0; k < f.size(); ++k) {
      StoreState(d, k, &out);
      d.Update(f[k], tau);
    }
    benchmark::DoNotOptimize(out.value.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(f.size()));
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(f.size()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
}

template <int Order, Discretization D>
void BM_LevantStep(benchmark::State& state) {
  const std::vector<double>& f = ReferenceRecording().theta;
  const double tau = ReferenceRecording().sample_time_s();
  typename LevantDifferentiator<Order>::Options options;
  options.discretization = D;
  options.lipschitz = AutomaticLipschitz(f, tau, Order, 3.0);
  LevantDifferentiator<Order> d(options);
  TimeWholeRecord(state, d, f, tau);
}

template <int Order, int FilteringOrder, Discretization D>
void BM_FilteringStep(benchmark::State& state) {
  const std::vector<double>& f = ReferenceRecording().theta;
  const double tau = ReferenceRecording().sample_time_s();
  typename FilteringDifferentiator<Order, FilteringOrder>::Options options;
  options.discretization = D;
  options.lipschitz = AutomaticLipschitz(f, tau, Order, 3.0);
  FilteringDifferentiator<Order, FilteringOrder> d(options);
  TimeWholeRecord(state, d, f, tau);
}

template <int Order>
void BM_LevantStepTwoChannels(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  const double tau = r.sample_time_s();
  typename LevantDifferentiator<Order>::Options theta_options;
  theta_options.lipschitz = AutomaticLipschitz(r.theta, tau, Order, 3.0);
  typename LevantDifferentiator<Order>::Options psi_options;
  psi_options.lipschitz = AutomaticLipschitz(r.psi, tau, Order, 3.0);
  LevantDifferentiator<Order> theta(theta_options);
  LevantDifferentiator<Order> psi(psi_options);
  Outputs theta_out(r.size());
  Outputs psi_out(r.size());
  for (auto _ : state) {
    theta.Reset(r.theta[0]);
    psi.Reset(r.psi[0]);
    for (std::size_t k = 0; k < r.size(); ++k) {
      StoreState(theta, k, &theta_out);
      StoreState(psi, k, &psi_out);
      theta.Update(r.theta[k], tau);
      psi.Update(r.psi[k], tau);
    }
    benchmark::DoNotOptimize(theta_out.value.data());
    benchmark::DoNotOptimize(psi_out.value.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * 2 * static_cast<std::int64_t>(r.size()));
  state.counters["channels"] = 2;
}

// ---------------------------------------------------------------------------------
// The fractional powers alone: p_j = |e|^{j/N}, j = 1 … N−1, N = n + 1, summed.

enum class PowerMethod {
  kPowEach,       // std::pow(a, j/N) for every j: N−1 pows
  kExpEach,       // one log, then exp(j/N · log a) for every j: 1 log + N−1 exps
  kRootProducts,  // r = exp(log(a)/N) once, then r^j by products (the general case)
  kSpecialRoot,   // r by sqrt/cbrt where N allows (2, 3, 4, 6, 8), then products
};

std::string Name(PowerMethod m) {
  switch (m) {
    case PowerMethod::kPowEach: return "pow-each";
    case PowerMethod::kExpEach: return "log-then-exp-each";
    case PowerMethod::kRootProducts: return "exp-log-root-products";
    case PowerMethod::kSpecialRoot: return "special-root-products";
  }
  return "?";
}

template <int N, PowerMethod M>
inline double SumOfPowers(double a) {
  double sum = 0.0;
  if constexpr (M == PowerMethod::kPowEach) {
    for (int j = 1; j < N; ++j) sum += std::pow(a, static_cast<double>(j) / N);
  } else if constexpr (M == PowerMethod::kExpEach) {
    const double log_a = std::log(a);
    for (int j = 1; j < N; ++j) sum += std::exp(log_a * (static_cast<double>(j) / N));
  } else {
    double r = 0.0;
    if constexpr (M == PowerMethod::kRootProducts) {
      r = std::exp(std::log(a) * (1.0 / N));
    } else {
      r = internal::RootOfMagnitude<N>(a);
    }
    double p = 1.0;
    for (int j = 1; j < N; ++j) {
      p *= r;
      sum += p;
    }
  }
  return sum;
}

// |e| log-uniform over [1e-12, 1e-4] rad, the range the output error of a converged
// differentiator sweeps on the reference records (fixed seed).
const std::vector<double>& PowerInputs() {
  static const std::vector<double> inputs = [] {
    std::mt19937_64 generator(7);
    std::uniform_real_distribution<double> exponent(-12.0, -4.0);
    std::vector<double> v(30'001);
    for (double& x : v) x = std::pow(10.0, exponent(generator));
    return v;
  }();
  return inputs;
}

template <int N, PowerMethod M>
void BM_FractionalPower(benchmark::State& state, bool chained) {
  const std::vector<double>& a = PowerInputs();
  for (auto _ : state) {
    double sum = 0.0;
    if (chained) {
      // The next input depends on the previous result (a tiny, non-zero feedback that
      // the compiler cannot fold away): latency, as in the differentiator loop.
      double feedback = 0.0;
      for (double x : a) {
        feedback = SumOfPowers<N, M>(x + 1e-300 * feedback);
        sum += feedback;
      }
    } else {
      for (double x : a) sum += SumOfPowers<N, M>(x);
    }
    KeepAlive(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(a.size()));
}

// ---------------------------------------------------------------------------------
// The runtime interface and the dataset.

void BM_Differentiate(benchmark::State& state, DifferentiatorOptions options) {
  const Recording& r = ReferenceRecording();
  const double tau = r.sample_time_s();
  const std::unique_ptr<Differentiator> differentiator = MakeDifferentiator(options);
  DerivativeEstimates estimates;
  for (auto _ : state) {
    estimates = differentiator->Differentiate(r.theta, tau);
    benchmark::DoNotOptimize(estimates.second.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.SetLabel(differentiator->Describe());
  state.counters["valid_begin_s"] = static_cast<double>(estimates.valid_begin) * tau;
}

// AutomaticLipschitz of the reference θ: the L the unrefined automatic mode uses.
double FixedLipschitz(int order) {
  return AutomaticLipschitz(ReferenceRecording().theta, ReferenceRecording().sample_time_s(),
                            order, HosmOptions().lipschitz_safety_factor);
}

void BM_AutomaticLipschitz(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  const double tau = r.sample_time_s();
  const LevantOptions defaults;
  double lipschitz = 0.0;
  for (auto _ : state) {
    lipschitz = AutomaticLipschitz(r.theta, tau, defaults.order,
                                   defaults.hosm.lipschitz_safety_factor);
    KeepAlive(lipschitz);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.counters["L"] = lipschitz;
}

// The argument: the order n, 0 the automatic order, −1 order best (the benchmarks' names).
void BM_DifferentiateRecording(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  DifferentiatorOptions options;
  const int order = static_cast<int>(state.range(0));
  if (order > 0) options.order = FixedOrder{order};
  if (order == 0) options.order = AutomaticOrder{};
  if (order < 0) options.order = BestOrder{};
  DifferentiatedDataset dataset;
  for (auto _ : state) {
    dataset = DifferentiateRecording(r, options);
    benchmark::DoNotOptimize(dataset.x.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.counters["valid_samples"] = static_cast<double>(dataset.valid_size());
}

void BM_DifferentiateRecordingAuto(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  DifferentiatorOptions options;
  options.kind = DifferentiatorKind::kAuto;
  options.order = AutomaticOrder{};
  DifferentiatedDataset dataset;
  for (auto _ : state) {
    dataset = DifferentiateRecording(r, options);
    benchmark::DoNotOptimize(dataset.x.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.SetLabel(dataset.theta_setting);
}

void BM_TuneRtsSmoother(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  RtsTuning tuning;
  for (auto _ : state) {
    RtsSmootherResult estimates;
    tuning = TuneRtsSmoother(r.theta, r.sample_time_s(), &estimates);
    benchmark::DoNotOptimize(estimates.first.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.SetLabel(tuning.Describe());
}

void BM_TuneKalmanFilter(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  KalmanTuning tuning;
  for (auto _ : state) {
    RtsSmootherResult estimates;
    tuning = TuneKalmanFilter(r.theta, r.sample_time_s(), &estimates);
    benchmark::DoNotOptimize(estimates.first.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.SetLabel(tuning.Describe());
}

// One pass of the filter at the setting TuneKalmanFilter chooses on the reference θ.
void BM_KalmanFilterAtRatio(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  const KalmanTuning tuning = TuneKalmanFilter(r.theta, r.sample_time_s());
  for (auto _ : state) {
    const RtsSmootherResult e = KalmanFilterAtRatio(r.theta, r.sample_time_s(),
                                                    tuning.first.model_order,
                                                    tuning.first.NoiseRatio());
    benchmark::DoNotOptimize(e.first.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
}

void BM_ChooseHosmOrder(benchmark::State& state) {
  const Recording& r = ReferenceRecording();
  OrderChoice choice;
  for (auto _ : state) {
    choice = ChooseHosmOrder({r.theta, r.psi}, r.sample_time_s());
    benchmark::DoNotOptimize(choice.order);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.counters["order"] = choice.order;
}

void BM_DifferentiatorScaling(benchmark::State& state) {
  const Recording& r = ReferenceSlice(state.range(0), kReferenceSigmaRad).recording;
  const double tau = r.sample_time_s();
  const std::unique_ptr<Differentiator> differentiator = MakeDifferentiator(LevantOptions{});
  for (auto _ : state) {
    DerivativeEstimates estimates = differentiator->Differentiate(r.theta, tau);
    benchmark::DoNotOptimize(estimates.second.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.size()));
  state.SetComplexityN(static_cast<std::int64_t>(r.size()));
}

// ---------------------------------------------------------------------------------
// Registration.

template <int Order>
void RegisterLevantOrder() {
  for (Discretization d : {Discretization::kEuler, Discretization::kTaylor}) {
    const std::string name =
        "BM_DifferentiatorStep/levant/order:" + std::to_string(Order) + "/" + Name(d);
    benchmark::RegisterBenchmark(name.c_str(), d == Discretization::kEuler
                                                   ? BM_LevantStep<Order, Discretization::kEuler>
                                                   : BM_LevantStep<Order, Discretization::kTaylor>)
        ->Unit(benchmark::kMicrosecond);
  }
}

template <int Order>
void RegisterFilteringOrder() {
  for (Discretization d : {Discretization::kEuler, Discretization::kTaylor}) {
    const std::string name = "BM_DifferentiatorStep/filtering/order:" + std::to_string(Order) +
                             "/nf:2/" + Name(d);
    benchmark::RegisterBenchmark(name.c_str(),
                                 d == Discretization::kEuler
                                     ? BM_FilteringStep<Order, 2, Discretization::kEuler>
                                     : BM_FilteringStep<Order, 2, Discretization::kTaylor>)
        ->Unit(benchmark::kMicrosecond);
  }
}

template <int Order>
void RegisterTwoChannels() {
  const std::string name =
      "BM_DifferentiatorStepTwoChannels/levant/order:" + std::to_string(Order) + "/taylor";
  benchmark::RegisterBenchmark(name.c_str(), BM_LevantStepTwoChannels<Order>)
      ->Unit(benchmark::kMicrosecond);
}

template <int N>
void RegisterPowers() {
  constexpr std::array kMethods = {PowerMethod::kPowEach, PowerMethod::kExpEach,
                                   PowerMethod::kRootProducts, PowerMethod::kSpecialRoot};
  using Function = void (*)(benchmark::State&, bool);
  constexpr std::array<Function, 4> kFunctions = {
      BM_FractionalPower<N, PowerMethod::kPowEach>, BM_FractionalPower<N, PowerMethod::kExpEach>,
      BM_FractionalPower<N, PowerMethod::kRootProducts>,
      BM_FractionalPower<N, PowerMethod::kSpecialRoot>};
  for (bool chained : {false, true}) {
    for (std::size_t m = 0; m < kMethods.size(); ++m) {
      const std::string name = "BM_FractionalPower/" + Name(kMethods[m]) +
                               "/n:" + std::to_string(N - 1) +
                               (chained ? "/chained" : "/independent");
      benchmark::RegisterBenchmark(name.c_str(), kFunctions[m], chained)
          ->Unit(benchmark::kMicrosecond);
    }
  }
}

template <int... Orders>
void RegisterLevant(std::integer_sequence<int, Orders...>) {
  (RegisterLevantOrder<Orders>(), ...);
}
template <int... Orders>
void RegisterFiltering(std::integer_sequence<int, Orders...>) {
  (RegisterFilteringOrder<Orders>(), ...);
}
template <int... Orders>
void RegisterTwoChannelOrders(std::integer_sequence<int, Orders...>) {
  (RegisterTwoChannels<Orders>(), ...);
}
template <int... Orders>
void RegisterPowerOrders(std::integer_sequence<int, Orders...>) {
  (RegisterPowers<Orders + 1>(), ...);
}

void RegisterAll(const BenchConfig& config) {
  if (config.smoke) {
    RegisterLevant(std::integer_sequence<int, 3, 5>());
    RegisterFiltering(std::integer_sequence<int, 3>());
    RegisterTwoChannelOrders(std::integer_sequence<int, 3>());
    RegisterPowerOrders(std::integer_sequence<int, 3, 4>());
  } else {
    RegisterLevant(std::integer_sequence<int, 1, 2, 3, 4, 5, 6, 7>());
    RegisterFiltering(std::integer_sequence<int, 1, 2, 3, 4, 5>());
    RegisterTwoChannelOrders(std::integer_sequence<int, 3, 5>());
    RegisterPowerOrders(std::integer_sequence<int, 1, 2, 3, 4, 5, 6, 7>());
  }

  // The runtime interface: every registered differentiator at its defaults, then the
  // HOSM ones by order and mode.
  for (const std::string& name : KnownDifferentiatorNames()) {
    DifferentiatorOptions options;
    options.kind = DifferentiatorKindFromString(name);
    // auto chooses its own order.
    if (options.kind == DifferentiatorKind::kAuto) options.order = AutomaticOrder{};
    benchmark::RegisterBenchmark(("BM_Differentiate/" + name).c_str(), BM_Differentiate, options)
        ->Unit(benchmark::kMicrosecond);
  }
  const std::vector<int> orders = config.smoke ? std::vector<int>{3} : std::vector<int>{2, 3, 5, 7};
  for (int order : orders) {
    for (DifferentiationMode mode :
         {DifferentiationMode::kCausal, DifferentiationMode::kForwardBackward}) {
      DifferentiatorOptions options;
      options.order = FixedOrder{order};
      options.mode = mode;
      const std::string name = "BM_Differentiate/levant/order:" + std::to_string(order) + "/" +
                               std::string(ToString(mode));
      benchmark::RegisterBenchmark(name.c_str(), BM_Differentiate, options)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  // Where the runtime interface spends its time beyond the step: the automatic L
  // (EstimateDerivativeBound) and its refinement (forward and time-reversed passes over
  // L0 · 3^j, j = 1 … −8).
  {
    DifferentiatorOptions options;
    options.hosm.refine_lipschitz = false;
    benchmark::RegisterBenchmark("BM_Differentiate/levant/order:5/L:auto-unrefined",
                                 BM_Differentiate, options)
        ->Unit(benchmark::kMicrosecond);
    options.hosm.lipschitz = FixedLipschitz(std::get<FixedOrder>(options.order).order);
    benchmark::RegisterBenchmark("BM_Differentiate/levant/order:5/L:fixed", BM_Differentiate,
                                 options)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark("BM_AutomaticLipschitz/order:5", BM_AutomaticLipschitz)
        ->Unit(benchmark::kMicrosecond);
  }
  auto* recording = benchmark::RegisterBenchmark("BM_DifferentiateRecording",
                                                 BM_DifferentiateRecording)
                        ->ArgName("order")
                        ->Unit(benchmark::kMillisecond);
  // 0 = the automatic order, −1 = order best (every candidate differentiates the record).
  for (int order : config.smoke ? std::vector<int>{5, 0} : std::vector<int>{3, 4, 5, 7, 0, -1}) {
    recording->Arg(order);
  }
  benchmark::RegisterBenchmark("BM_ChooseHosmOrder", BM_ChooseHosmOrder)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_DifferentiateRecording/auto", BM_DifferentiateRecordingAuto)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_TuneRtsSmoother", BM_TuneRtsSmoother)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_TuneKalmanFilter", BM_TuneKalmanFilter)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_KalmanFilterAtRatio", BM_KalmanFilterAtRatio)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_DifferentiatorScaling", BM_DifferentiatorScaling)
      ->RangeMultiplier(10)
      ->Range(1'000, config.smoke ? 10'000 : kLongestRecord)
      ->Complexity(benchmark::oN)
      ->Unit(benchmark::kMillisecond);
}

}  // namespace
}  // namespace hosmid::bench

int main(int argc, char** argv) {
  return hosmid::bench::BenchmarkMain(argc, argv, hosmid::bench::RegisterAll);
}
