// The smooth microfacet BRDF that glints converge to: anisotropic Beckmann
// NDF, its height-correlated Smith masking-shadowing, Schlick's Fresnel.
// Directions are in the local shading frame (x = +u, y = +v, z = normal).

// Beckmann slope density P22(s; a) = exp(-(sx^2/ax^2 + sy^2/ay^2)) / (pi ax ay).
float beckmann_p22(vec2 slope, vec2 alpha) {
    vec2 r = slope / alpha;
    return exp(-dot(r, r)) / (PI * alpha.x * alpha.y);
}

// D(wm) = P22(slope(wm)) / cos^4(theta_m): the NDF over projected area.
float beckmann_D(vec3 wm, vec2 alpha) {
    if (wm.z <= 0.0) return 0.0;
    float c2 = wm.z * wm.z;
    return beckmann_p22(-wm.xy / wm.z, alpha) / (c2 * c2);
}

// Smith Lambda for Beckmann, Walter et al. 2007's rational approximation
// (within 0.4% of the erf form) with the roughness projected on w's azimuth.
float beckmann_lambda(vec3 w, vec2 alpha) {
    float sin2 = max(1.0 - w.z * w.z, 0.0);
    if (sin2 <= 1e-12) return 0.0;
    float a2 = (w.x * w.x * alpha.x * alpha.x + w.y * w.y * alpha.y * alpha.y) / sin2;
    float a = abs(w.z) / (sqrt(a2) * sqrt(sin2));  // 1 / (alpha tan theta)
    if (a >= 1.6) return 0.0;
    return (1.0 - 1.259 * a + 0.396 * a * a) / (3.535 * a + 2.181 * a * a);
}

float smith_G2(vec3 wo, vec3 wi, vec2 alpha) {
    return 1.0 / (1.0 + beckmann_lambda(wo, alpha) + beckmann_lambda(wi, alpha));
}

vec3 fresnel_schlick(vec3 f0, float cos_theta) {
    float m = 1.0 - saturate(cos_theta);
    float m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}
