// Binomial counts of reflecting microdetails (talk: "one simple binomial
// distribution of microdetail counts"; docs/accuracy.md section 1).
#include "lib/common.glsl"

// Inverse error function: Giles, "Approximating the erfinv function" (GPU
// Computing Gems, 2011), single-precision branch pair, relative error < 4e-7.
float erfinv_(float x) {
    float w = -log((1.0 - x) * (1.0 + x));
    float p;
    if (w < 5.0) {
        w = w - 2.5;
        p = 2.81022636e-08;
        p = 3.43273939e-07 + p * w;
        p = -3.5233877e-06 + p * w;
        p = -4.39150654e-06 + p * w;
        p = 0.00021858087 + p * w;
        p = -0.00125372503 + p * w;
        p = -0.00417768164 + p * w;
        p = 0.246640727 + p * w;
        p = 1.50140941 + p * w;
    } else {
        w = sqrt(w) - 3.0;
        p = -0.000200214257;
        p = 0.000100950558 + p * w;
        p = 0.00134934322 + p * w;
        p = -0.00367342844 + p * w;
        p = 0.00573950773 + p * w;
        p = -0.0076224613 + p * w;
        p = 0.00943887047 + p * w;
        p = 1.00167406 + p * w;
        p = 2.83297682 + p * w;
    }
    return p * x;
}

// Standard normal quantile. The factor sqrt(2) is the one the original's
// normal branch lacked (docs/methods-background.md: half the intended variance).
float normal_quantile(float u) {
    return 1.41421356237 * erfinv_(2.0 * u - 1.0);
}

// Above this variance n p (1 - p) a skew-corrected normal deviate replaces
// the exact walk: its mean and variance are exact, and the walk would need
// more than 60 steps.
#ifndef BINOMIAL_NORMAL_VARIANCE
#define BINOMIAL_NORMAL_VARIANCE 24.0
#endif
#define BINOMIAL_MAX_WALK 96

// K ~ Binomial(n, p) as a deterministic function of two uniforms:
//  u  the quantile: for fixed u the count is non-decreasing in p and in n
//     (the inverse CDF of a stochastically increasing family), so a slowly
//     moving light or a growing coverage changes few counts; exactly so in
//     the walk and in the normal branch, nearly so where they meet (below);
//  r  rounds a non-integer n to floor(n + r), so E[K] = n p exactly for any
//     real n >= 0, including n < 1 (a cell holding less than one microdetail
//     on average is empty or holds one).
// Small counts: an exact inverse-CDF walk from P(0) = (1 - p)^m, computed as
// exp(m log1p(-p)) so that tiny p loses nothing. For p > 1/2 the walk runs on
// the complement, m - Binomial(m, 1 - p) with 1 - u, which keeps P(0) far
// from underflow and the walk short; the count stays non-decreasing in p.
float binomial_walk(float m, float p, float u) {
    float q = p / (1.0 - p);
    float pmf = exp(m * log1p_(-p));
    float cdf = pmf;
    float k = 0.0;
    float mean = m * p;
    for (int i = 0; i < BINOMIAL_MAX_WALK; ++i) {
        if (cdf >= u || k >= m) break;
        // The float32 running sum stops short of 1 (by ~1e-7) while u reaches
        // 1 - 3e-8: past the mode, once the remaining mass is below float
        // resolution, stop instead of walking on to the cap (a firefly).
        if (k > mean && pmf < 6e-8 * cdf) break;
        pmf *= (m - k) / (k + 1.0) * q;
        k += 1.0;
        cdf += pmf;
    }
    return k;
}

float binomial_draw(float n, float p, float u, float r) {
    p = clamp(p, 0.0, 1.0);
    float mean = n * p;
    float var = mean * (1.0 - p);
    if (var > BINOMIAL_NORMAL_VARIANCE) {
        // Cornish-Fisher: the normal deviate plus the binomial's skewness term
        // (1 - 2p)(z^2 - 1)/6, rounded to whole microdetails as the walk's
        // counts are, so that the two branches nearly agree where they meet
        // (with a plain normal deviate 44% of the counts step down as the
        // variance crosses the switch, by up to 3; with this 0.02%, in the
        // far tails: tests/test_binomial.py).
        // Mean exact, variance exact plus the 1/12 of the rounding.
        float z = normal_quantile(u);
        float x = mean + sqrt(var) * z + (1.0 - 2.0 * p) * (z * z - 1.0) * (1.0 / 6.0);
        return max(0.0, ceil(x - 0.5));
    }
    float m = floor(n + r);
    if (m < 0.5 || p <= 0.0) return 0.0;
    if (p >= 1.0) return m;
    if (p > 0.5) return m - binomial_walk(m, 1.0 - p, 1.0 - u);
    return binomial_walk(m, p, u);
}
