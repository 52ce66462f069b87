#include "speleo/occupancy/gmm_sampler.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "speleo/occupancy/detail/mt64_stream.hpp"

namespace speleo::occupancy {
namespace {

/// Marsaglia & Tsang (2000), "The Ziggurat Method for Generating Random Variables", 128 layers: the
/// layer edges x_i (w = x_i / 2^31), f(x_i) = exp(-x_i^2 / 2), and k_i = 2^31 x_{i-1} / x_i.
struct Ziggurat {
  static constexpr double kR = 3.442619855899;  // the base layer's edge
  std::array<std::uint32_t, 128> k{};
  std::array<double, 128> w{}, f{};
  Ziggurat() {
    const double m1 = 2147483648.0;
    const double v = 9.91256303526217e-3;  // each layer's area
    double dn = kR, tn = dn;
    const double q = v / std::exp(-0.5 * dn * dn);
    k[0] = static_cast<std::uint32_t>((dn / q) * m1);
    k[1] = 0;
    w[0] = q / m1;
    w[127] = dn / m1;
    f[0] = 1.0;
    f[127] = std::exp(-0.5 * dn * dn);
    for (int i = 126; i >= 1; --i) {
      dn = std::sqrt(-2.0 * std::log(v / dn + std::exp(-0.5 * dn * dn)));
      k[i + 1] = static_cast<std::uint32_t>((dn / tn) * m1);
      tn = dn;
      f[i] = std::exp(-0.5 * dn * dn);
      w[i] = dn / m1;
    }
  }
};

const Ziggurat& ziggurat() {
  static const Ziggurat z;
  return z;
}

/// Uniform in (0, 1), never 0 (its log is taken).
template <class Engine>
double open_uniform(Engine& rng) {
  return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
}

template <class Engine>
[[gnu::noinline]] double normal_slow(Engine& rng, const Ziggurat& z, std::int32_t hz, unsigned iz) {
  while (true) {
    const double x = hz * z.w[iz];
    if (iz == 0) {  // the tail beyond kR
      double tx, ty;
      do {
        tx = -std::log(open_uniform(rng)) / Ziggurat::kR;
        ty = -std::log(open_uniform(rng));
      } while (ty + ty < tx * tx);
      return hz > 0 ? Ziggurat::kR + tx : -Ziggurat::kR - tx;
    }
    if (z.f[iz] + open_uniform(rng) * (z.f[iz - 1] - z.f[iz]) < std::exp(-0.5 * x * x)) return x;
    const std::uint64_t u = rng();
    iz = static_cast<unsigned>(u & 127u);
    hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(u >> 32));
    if (static_cast<std::uint32_t>(std::abs(static_cast<std::int64_t>(hz))) < z.k[iz]) return hz * z.w[iz];
  }
}

/// One standard normal from @p rng (std::mt19937_64 or a detail::Mt64Stream of one: the same numbers); the
/// fast path inlined into its callers, the rare rest out of line.
template <class Engine>
[[gnu::always_inline]] inline double normal(Engine& rng, const Ziggurat& z) {
  // Layer from the low 7 bits, signed abscissa from the high 32: independent bits of one draw.
  const std::uint64_t u = rng();
  const auto iz = static_cast<unsigned>(u & 127u);
  const auto hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(u >> 32));
  if (static_cast<std::uint32_t>(std::abs(static_cast<std::int64_t>(hz))) < z.k[iz]) return hz * z.w[iz];
  return normal_slow(rng, z, hz, iz);
}

}  // namespace

double standard_normal(std::mt19937_64& rng) {
  return normal(rng, ziggurat());
}

GmmSampler::GmmSampler(const gmm::GaussianMixture& mixture) {
  const auto& cs = mixture.components();
  if (cs.empty()) throw std::invalid_argument("GmmSampler: the mixture is empty");
  if (cs.size() > (std::size_t{1} << 31)) throw std::invalid_argument("GmmSampler: too many components");
  double sum = 0.0;
  for (const gmm::Gaussian& g : cs) {
    if (!(std::isfinite(g.weight) && g.weight >= 0.0f))
      throw std::invalid_argument("GmmSampler: a weight is negative or not finite");
    sum += g.weight;
    Eigen::LLT<Eigen::Matrix3d> llt(g.cov.cast<double>());
    if (llt.info() != Eigen::Success)
      throw std::invalid_argument("GmmSampler: a covariance is not positive definite");
    components_.push_back({g.mean.cast<double>(), llt.matrixL()});
  }
  if (!(sum > 0.0)) throw std::invalid_argument("GmmSampler: the weights sum to 0");

  // Vose's alias table: bin i keeps its own component with probability p_i, else gives alias_[i].
  const std::size_t n = cs.size();
  std::vector<double> p(n);
  std::vector<std::uint32_t> small, large;
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = static_cast<double>(cs[i].weight) * static_cast<double>(n) / sum;
    (p[i] < 1.0 ? small : large).push_back(static_cast<std::uint32_t>(i));
  }
  alias_.resize(n);
  for (std::size_t i = 0; i < n; ++i) alias_[i] = static_cast<std::uint32_t>(i);
  threshold_.assign(n, std::uint64_t{1} << 32);  // keep always
  while (!small.empty() && !large.empty()) {
    const std::uint32_t s = small.back(), l = large.back();
    small.pop_back();
    threshold_[s] = static_cast<std::uint64_t>(std::ldexp(p[s], 32));
    alias_[s] = l;
    p[l] = (p[l] + p[s]) - 1.0;
    if (p[l] < 1.0) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // What is left holds p = 1 up to rounding: always kept.
}

template <class Engine>
Eigen::Vector3f GmmSampler::draw_from(Engine& rng) const {
  const std::uint64_t u = rng();
  auto bin = static_cast<std::uint32_t>(((u >> 32) * components_.size()) >> 32);
  if ((u & 0xffffffffu) >= threshold_[bin]) bin = alias_[bin];
  const Component& c = components_[bin];
  const Ziggurat& z = ziggurat();
  const double z0 = normal(rng, z), z1 = normal(rng, z), z2 = normal(rng, z);
  const Eigen::Matrix3d& l = c.factor;  // lower triangular: x = mu + L z
  return Eigen::Vector3d(c.mean.x() + l(0, 0) * z0, c.mean.y() + (l(1, 0) * z0 + l(1, 1) * z1),
                         c.mean.z() + (l(2, 0) * z0 + l(2, 1) * z1 + l(2, 2) * z2))
      .cast<float>();
}

Eigen::Vector3f GmmSampler::draw(std::mt19937_64& rng) const {
  return draw_from(rng);
}

void GmmSampler::sample(std::size_t count, std::mt19937_64& rng, std::vector<Eigen::Vector3f>& out) const {
  out.reserve(out.size() + count);
  detail::Mt64Stream stream(rng);  // rng's numbers, drawn faster; rng is advanced past them at the end
  for (std::size_t i = 0; i < count; ++i) out.push_back(draw_from(stream));
}

std::vector<Eigen::Vector3f> GmmSampler::sample(std::size_t count, std::mt19937_64& rng) const {
  std::vector<Eigen::Vector3f> out;
  sample(count, rng, out);
  return out;
}

}  // namespace speleo::occupancy
