// The biscale Beckmann model of the talk (docs/accuracy.md section 1).
//
// Microdetails with NDF D_l (roughness alpha_l) are instantiated with
// orientations drawn from D_mu; Gaussians convolve by adding variances, so
// alpha_mu^2 = alpha_g^2 - alpha_l^2 makes D_g = D_mu (*) D_l exact. One
// microdetail reflects "with its maximum reflectivity D_l(0) or not at all"
// with probability D_l(h - x) / D_l(0); averaged over D_mu this is
//     P_g(h) = D_g(h) / D_l(0) = P22(s_h; alpha_g) / P22(0; alpha_l),
// the cos^4 of the change of variables cancelling. A count K of N
// microdetails then gives D~ = (K / N) D_l(0), and E[D~] = D_g.
#include "lib/common.glsl"
#include "lib/material.glsl"
#include "lib/beckmann.glsl"
#include "lib/glint_api.glsl"

struct Biscale {
    vec2 alpha_g;
    vec2 alpha_l;
    vec2 alpha_mu;  // meso roughness: sqrt(alpha_g^2 - alpha_l^2) per axis
    float p;        // P_g(wm): probability that one microdetail reflects
    float peak;     // D_l(0) at wm: P22(0; alpha_l) / cos^4(theta_m)
};

Biscale biscale(vec3 wm, vec2 alpha_g, vec2 alpha_l) {
    Biscale b;
    b.alpha_g = alpha_g;
    // The host rejects alpha_l >= alpha_g (and lib/maps.glsl keeps a mapped
    // one below); the clamp only keeps a shader being edited by hand finite.
    b.alpha_l = min(alpha_l, alpha_g * 0.999);
    b.alpha_mu = sqrt(max(b.alpha_g * b.alpha_g - b.alpha_l * b.alpha_l, vec2(1e-12)));
    float c2 = max(wm.z, 1e-6);
    c2 *= c2;
    b.peak = 1.0 / (PI * b.alpha_l.x * b.alpha_l.y * c2 * c2);
    vec2 r = (-wm.xy / max(wm.z, 1e-6)) / b.alpha_g;
    b.p = wm.z > 0.0 ? (b.alpha_l.x * b.alpha_l.y) / (b.alpha_g.x * b.alpha_g.y) * exp(-dot(r, r)) : 0.0;
    return b;
}

// The model at a pixel: its half vector and its (mapped) roughnesses.
Biscale biscale(GlintInput g) {
    return biscale(g.wm, g.alpha_g, g.alpha_l);
}
