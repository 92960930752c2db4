#include "beam_modes.hpp"

#include <cmath>

namespace ufm {
namespace plant {

namespace {
// Frequency equation divided by cosh bL, so it stays O(1) for the higher roots.
double freq_eq(double mu, double b)
{
    return 1.0 / std::cosh(b) + std::cos(b) + mu * b * (std::cos(b) * std::tanh(b) - std::sin(b));
}

double phi_raw(double bl, double xi)
{
    const double s = (std::cosh(bl) + std::cos(bl)) / (std::sinh(bl) + std::sin(bl));
    const double z = bl * xi;
    return std::cosh(z) - std::cos(z) - s * (std::sinh(z) - std::sin(z));
}
}  // namespace

int beam_roots(double mu, int n, double *bl)
{
    // Scan and bisect: the roots are simple and at least ~pi apart, a 0.01 grid cannot skip one.
    int found = 0;
    const double step = 0.01;
    double a = 0.05, fa = freq_eq(mu, a);
    while (found < n && a < 60.0) {
        const double b = a + step, fb = freq_eq(mu, b);
        if ((fa < 0.0) != (fb < 0.0)) {
            double lo = a, hi = b, flo = fa;
            for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
                const double mid = 0.5 * (lo + hi), fm = freq_eq(mu, mid);
                if ((fm < 0.0) == (flo < 0.0)) {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            bl[found++] = 0.5 * (lo + hi);
        }
        a = b;
        fa = fb;
    }
    return found;
}

double beam_phi(double bl, double xi)
{
    return phi_raw(bl, xi) / phi_raw(bl, 1.0);
}

double beam_freq_hz(double bl, double EI, double rho, double L)
{
    const double pi = 3.14159265358979323846;
    return bl * bl * std::sqrt(EI / (rho * L * L * L * L)) / (2.0 * pi);
}

}  // namespace plant
}  // namespace ufm
