#include "dem_stochastic/wall_model.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace granular::dem
{
using core::require;

namespace
{
// Adds the integrals of V(x) = c0 + c1 x + c2 x^2 over [0, h] while sliding.
void add_sliding(Integrals& acc, double h, double c0, double c1, double c2, double T, double P_start,
                 double P_end)
{
  const double h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
  acc.V += c0 * h + 0.5 * c1 * h2 + c2 * h3 / 3.0;
  acc.V2 += c0 * c0 * h + c0 * c1 * h2 + (c1 * c1 + 2.0 * c0 * c2) * h3 / 3.0 + 0.5 * c1 * c2 * h4 +
            c2 * c2 * h5 / 5.0;
  // Net force T - P integrated with the trapezoid rule (exact: P is linear),
  // independently of the velocity update, for the impulse bookkeeping.
  acc.impulse += h * (T - 0.5 * (P_start + P_end));
}
} // namespace

StochasticWallModel::StochasticWallModel(std::shared_ptr<const ForceDistribution> distribution,
                                         double static_ratio, double node_spacing)
    : dist_(std::move(distribution)), r_(static_ratio), k_(node_spacing)
{
  if (!dist_)
    throw core::InvalidArgument("StochasticWallModel: distribution must not be None");
  require(std::isfinite(static_ratio) && static_ratio >= 1.0, "static_ratio", static_ratio,
          "[1, inf) (mu_static >= mu_dynamic)");
  require(std::isfinite(node_spacing) && node_spacing > 0.0, "node_spacing", node_spacing, "(0, inf)");
}

void StochasticWallModel::advance_segment(double T, double P0, double P1, double& V, bool& stuck,
                                          Integrals& acc) const
{
  const double s = (P1 - P0) / k_; // dP/dt on this segment
  double t = 0.0;
  // Set when the grain has just been freed: from then on T - P >= 0 holds
  // physically, and round-off in P(t) must not stick it again at once.
  bool freed = false;
  int guard = 0;
  for (; guard < 16 && t < k_; ++guard)
  {
    const double P = P0 + s * t;
    if (stuck)
    {
      if (T > r_ * P)
      {
        stuck = false; // the new segment starts below the static threshold
        freed = true;
        ++acc.events;
        continue;
      }
      // Stays stuck until r P(t) falls to T (only if P decreases).
      double t_free = k_;
      if (s < 0.0)
        t_free = std::min(k_, (T / r_ - P0) / s);
      t_free = std::max(t_free, t);
      acc.stuck += t_free - t;
      t = t_free;
      if (t < k_)
      {
        stuck = false;
        freed = true;
        ++acc.events;
      }
      continue;
    }
    // Sliding: V(t + x) = V + a x - (s/2) x^2 with a = T - P(t).
    const double a = freed ? std::max(T - P, 0.0) : T - P;
    freed = false;
    const double left = k_ - t;
    if (V <= 0.0)
    {
      V = 0.0;
      if (a < 0.0 || (a == 0.0 && s >= 0.0))
      {
        stuck = true; // no motion can start: T <= P <= r P
        ++acc.events;
        continue;
      }
    }
    // First time V returns to zero: the smallest positive root of
    // -(s/2) x^2 + a x + V = 0, each case in its cancellation-free form.
    double x_stop = INFINITY;
    const double disc = a * a + 2.0 * s * V;
    if (s > 0.0)
      x_stop = a >= 0.0 ? (a + std::sqrt(disc)) / s : 2.0 * V / (std::sqrt(disc) - a);
    else if (s < 0.0)
    {
      if (a < 0.0 && disc >= 0.0)
        x_stop = 2.0 * V / (std::sqrt(disc) - a);
    }
    else if (a < 0.0)
      x_stop = -V / a;
    if (x_stop <= left)
    {
      add_sliding(acc, x_stop, V, a, -0.5 * s, T, P, P + s * x_stop);
      t += x_stop;
      V = 0.0;
      stuck = true;
      ++acc.events;
      continue;
    }
    add_sliding(acc, left, V, a, -0.5 * s, T, P, P1);
    V = std::max(0.0, V + a * left - 0.5 * s * left * left);
    t = k_;
  }
  // At most three transitions fit in one linear segment; more means the
  // event logic failed, which must not pass silently.
  if (t < k_)
    throw core::SolverError("stochastic wall: segment not completed after " + std::to_string(guard) +
                            " events (T' = " + core::fmt(T) + ", P = " + core::fmt(P0) + " -> " +
                            core::fmt(P1) + ", t = " + core::fmt(t) + ")");
  acc.time += k_;
}

PathResult StochasticWallModel::integrate_path(double T, const std::vector<double>& nodes, double V0) const
{
  require(std::isfinite(T) && T >= 0.0, "T_prime", T, "[0, inf)");
  require(V0 >= 0.0, "V0", V0, "[0, inf)");
  if (nodes.size() < 2)
    throw core::InvalidArgument("integrate_path: need at least 2 force nodes");
  PathResult r;
  double V = V0;
  bool stuck = V0 == 0.0 && T <= r_ * nodes[0];
  for (std::size_t j = 0; j + 1 < nodes.size(); ++j)
  {
    require(nodes[j] >= 0.0, "nodes", nodes[j], "[0, inf)");
    advance_segment(T, nodes[j], nodes[j + 1], V, stuck, r.totals);
  }
  r.V_end = V;
  r.stuck_end = stuck;
  return r;
}

namespace
{
double mean(const Eigen::ArrayXd& x) { return x.mean(); }
double sample_var(const Eigen::ArrayXd& x)
{
  const double m = x.mean();
  return x.size() > 1 ? (x - m).square().sum() / double(x.size() - 1) : 0.0;
}
double sample_cov(const Eigen::ArrayXd& x, const Eigen::ArrayXd& y)
{
  return x.size() > 1 ? ((x - x.mean()) * (y - y.mean())).sum() / double(x.size() - 1) : 0.0;
}
} // namespace

RunStatistics StochasticWallModel::run(double T, double duration, int grains, int blocks, double burn_in,
                                       std::uint64_t seed, std::uint64_t stream) const
{
  require(std::isfinite(T) && T > 0.0 && T < 1.0, "T_prime", T, "(0, 1)");
  require(std::isfinite(duration) && duration > 0.0, "duration", duration, "(0, inf) rearrangement times");
  require(grains >= 1, "grains", grains, "[1, inf)");
  require(blocks >= 2, "blocks", blocks, "[2, inf)");
  require(std::isfinite(burn_in) && burn_in >= 0.0, "burn_in", burn_in, "[0, inf)");
  // Every count below is a product of user inputs: computed in floating
  // point first and refused beyond what can be stored or run, so that no
  // integer overflows and no out-of-range double is cast (both undefined).
  const double samples = double(grains) * double(blocks);
  require(samples <= double(max_samples), "grains * blocks", samples,
          [] { return "[2, " + std::to_string(max_samples) + "] block samples (3 doubles each in memory)"; });
  const double per_block_real = std::max(1.0, std::ceil(duration / (k_ * blocks)));
  const double burn_real = std::ceil(burn_in / k_);
  const double segments_real = (burn_real + per_block_real * blocks) * grains;
  require(segments_real <= max_segments, "duration", duration, [] {
    return "a run of at most " + core::fmt(max_segments) +
           " force segments in all: grains x (burn_in + duration) / node_spacing";
  });
  const long long per_block = static_cast<long long>(per_block_real);
  const long long n_burn = static_cast<long long>(burn_real);

  Random rng(seed, stream);
  const Eigen::Index G = grains;
  Eigen::ArrayXd V = Eigen::ArrayXd::Zero(G);
  Eigen::Array<bool, Eigen::Dynamic, 1> stuck(G);
  Eigen::ArrayXd P0(G), P1(G);
  dist_->sample(rng, P0);
  for (Eigen::Index g = 0; g < G; ++g)
    stuck[g] = T <= r_ * P0[g];

  RunStatistics st;
  st.T = T;
  st.samples = static_cast<Eigen::Index>(samples);
  st.block_V.resize(st.samples);
  st.block_V2.resize(st.samples);
  st.block_stuck.resize(st.samples);
  std::vector<Integrals> acc(G);
  Integrals total;

  auto step_all = [&](std::vector<Integrals>& into) {
    dist_->sample(rng, P1);
    for (Eigen::Index g = 0; g < G; ++g)
      advance_segment(T, P0[g], P1[g], V[g], stuck[g], into[g]);
    P0.swap(P1);
  };
  {
    std::vector<Integrals> discard(G);
    for (long long j = 0; j < n_burn; ++j)
      step_all(discard);
  }
  for (int b = 0; b < blocks; ++b)
  {
    std::fill(acc.begin(), acc.end(), Integrals{});
    for (long long j = 0; j < per_block; ++j)
      step_all(acc);
    for (Eigen::Index g = 0; g < G; ++g)
    {
      const Eigen::Index i = g * Eigen::Index(blocks) + b;
      st.block_V[i] = acc[g].V / acc[g].time;
      st.block_V2[i] = acc[g].V2 / acc[g].time;
      st.block_stuck[i] = acc[g].stuck / acc[g].time;
      total.add(acc[g]);
    }
  }
  st.segments = static_cast<long long>(segments_real);
  st.events = total.events;

  const double n = st.samples;
  st.V_mean = mean(st.block_V);
  st.V2_mean = mean(st.block_V2);
  st.stick_fraction = mean(st.block_stuck);
  st.V_mean_err = std::sqrt(sample_var(st.block_V) / n);
  st.stick_fraction_err = std::sqrt(sample_var(st.block_stuck) / n);
  // Variance of V' from the means of V and V^2; its error by the delta
  // method with the block covariance.
  st.V_var = std::max(0.0, st.V2_mean - st.V_mean * st.V_mean);
  const double m = st.V_mean;
  const double var_var = sample_var(st.block_V2) + 4.0 * m * m * sample_var(st.block_V) -
                         4.0 * m * sample_cov(st.block_V, st.block_V2);
  st.V_var_err = std::sqrt(std::max(0.0, var_var) / n);

  // Convergence in simulated time: the first and second halves of the
  // blocks must agree within three standard errors.
  Eigen::ArrayXd first(G * (blocks / 2)), second(G * (blocks - blocks / 2));
  Eigen::Index i1 = 0, i2 = 0;
  for (int g = 0; g < grains; ++g)
    for (int b = 0; b < blocks; ++b)
      (b < blocks / 2 ? first[i1++] : second[i2++]) = st.block_V[g * Eigen::Index(blocks) + b];
  st.V_mean_first_half = mean(first);
  st.V_mean_second_half = mean(second);
  const double se = std::sqrt(sample_var(first) / first.size() + sample_var(second) / second.size());
  st.converged = std::abs(st.V_mean_first_half - st.V_mean_second_half) <= 3.0 * se || se == 0.0;
  return st;
}

} // namespace granular::dem
