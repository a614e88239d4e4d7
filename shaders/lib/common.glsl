// Constants and small helpers shared by every program.
const float PI = 3.14159265358979;
const float INV_PI = 0.31830988618379;

float saturate(float x) { return clamp(x, 0.0, 1.0); }

// log(1 + x) without the cancellation of 1 + x for small |x|: the binomial
// draws need (1 - p)^N = exp(N log1p(-p)) for p down to 1e-12 (docs/methods-background.md:
// "precision loss of (1 - p)^N for small p"). Series to x^5 below 0.01:
// truncation error below x^6/6 < 2e-13; above, log(1 + x) is accurate to 6e-6.
float log1p_(float x) {
    if (abs(x) < 0.01) {
        return x * (1.0 - x * (0.5 - x * (1.0 / 3.0 - x * (0.25 - x * 0.2))));
    }
    return log(1.0 + x);
}
