// Environment light for the smooth part of the material and the background
// (glintview/environment/, shaders/README.md "Environment"). Needs lib/common.glsl
// (PI) before it. Directions are world space, right-handed, +z up.
//
// Equirectangular layout (glintview/environment/equirect.py): a direction at
// polar angle t from +z and azimuth p (from +x toward +y) is at
// u = (1 - p / pi) / 2, v = t / pi: the centre column faces +x, v = 0 is +z.
// uEnvRotation R turns the environment about +z: a world direction d reads the
// map at Rz(-R) d.

uniform float uEnvIntensity;      // environment.intensity: factor of every lookup (0: no environment)
uniform float uEnvRotation;       // environment.rotation, radians about +z
uniform vec3 uEnvSH[9];           // c_lm = (A_l / pi) L_lm: sum c_lm Y_lm(n) = E(n) / pi (Ramamoorthi & Hanrahan 2001)
uniform sampler2D uEnvBackground; // radiance, mipmapped
uniform sampler2D uEnvSpecular;   // prefiltered lobe: mip level k at alpha_k (below)
uniform sampler2D uEnvBrdf;       // split-sum (A, B): x = n.v, y = alpha coordinate

// glintview/environment/prefilter.py and brdf.py (a test keeps them equal):
// alpha_k = ENV_ALPHA_MIN (ENV_ALPHA_MAX / ENV_ALPHA_MIN)^(k / (ENV_LEVELS - 1))
const float ENV_ALPHA_MIN = 0.01;
const float ENV_ALPHA_MAX = 1.0;
const float ENV_LEVELS = 7.0;
const float ENV_BRDF_ALPHA_TEXELS = 32.0;

vec3 env_to_map(vec3 d) {
    float c = cos(uEnvRotation), s = sin(uEnvRotation);
    return vec3(c * d.x + s * d.y, -s * d.x + c * d.y, d.z);  // Rz(-R) d
}

vec2 env_uv(vec3 d_map) {
    float p = atan(d_map.y, d_map.x);                 // (-pi, pi]
    float t = acos(clamp(d_map.z, -1.0, 1.0));
    return vec2(0.5 - p * (0.5 * INV_PI), t * INV_PI);  // u in [0, 1): the texture repeats in u
}

// The radiance seen toward dir_world, times uEnvIntensity, filtered over the
// pixel's footprint: call it in uniform control flow (screen derivatives).
// The derivative of u is taken modulo 1, so the seam at u = 0 is no edge.
vec3 env_background(vec3 dir_world) {
    vec2 uv = env_uv(env_to_map(normalize(dir_world)));
    vec2 dx = dFdx(uv), dy = dFdy(uv);
    dx.x -= round(dx.x);
    dy.x -= round(dy.x);
    return textureGrad(uEnvBackground, uv, dx, dy).rgb * uEnvIntensity;
}

// The same at an explicit level of detail (0: full resolution), anywhere.
vec3 env_background_lod(vec3 dir_world, float lod) {
    return textureLod(uEnvBackground, env_uv(env_to_map(normalize(dir_world))), lod).rgb * uEnvIntensity;
}

// E(n) / pi times uEnvIntensity: the diffuse body is albedo * env_irradiance(n).
// E(n) / pi = sum_lm c_lm Y_lm(n) with the real harmonics of Ramamoorthi and
// Hanrahan's eq. 3; clamped at 0 (the 9-term series can ring below 0 opposite
// a strong light).
vec3 env_irradiance(vec3 n_world) {
    vec3 n = env_to_map(normalize(n_world));
    vec3 e = uEnvSH[0] * 0.28209479177
           + (uEnvSH[1] * n.y + uEnvSH[2] * n.z + uEnvSH[3] * n.x) * 0.48860251190
           + (uEnvSH[4] * (n.x * n.y) + uEnvSH[5] * (n.y * n.z) + uEnvSH[7] * (n.x * n.z)) * 1.09254843059
           + uEnvSH[6] * (0.31539156525 * (3.0 * n.z * n.z - 1.0))
           + uEnvSH[8] * (0.54627421529 * (n.x * n.x - n.y * n.y));
    return max(e, vec3(0.0)) * uEnvIntensity;
}

// s = log(alpha / ENV_ALPHA_MIN) / log(ENV_ALPHA_MAX / ENV_ALPHA_MIN) in [0, 1],
// alpha = sqrt(ax ay): the isotropic lobe of the same area (anisotropy's
// stretch of the reflection is not prefiltered).
float env_alpha_coord(vec2 alpha) {
    float a = clamp(sqrt(alpha.x * alpha.y), ENV_ALPHA_MIN, ENV_ALPHA_MAX);
    return log(a / ENV_ALPHA_MIN) / log(ENV_ALPHA_MAX / ENV_ALPHA_MIN);
}

// The split-sum specular (Karis 2013): the environment prefiltered with the
// Beckmann lobe at the reflection r = reflect(-wo, n) (n = v = r assumed in
// the prefilter), times the directional albedo f0 A + B of the shading pass's
// BRDF (Schlick F, height-correlated Smith G2 and D of lib/beckmann.glsl),
// times uEnvIntensity. wo: toward the viewer; both world space, unit length.
vec3 env_specular(vec3 wo_world, vec3 n_world, vec2 alpha, vec3 f0) {
    float mu = dot(n_world, wo_world);
    if (mu <= 0.0) return vec3(0.0);
    vec3 r = reflect(-wo_world, n_world);
    float s = env_alpha_coord(alpha);
    vec3 pre = textureLod(uEnvSpecular, env_uv(env_to_map(r)), s * (ENV_LEVELS - 1.0)).rgb;
    vec2 ab = texture(uEnvBrdf, vec2(mu, (0.5 + s * (ENV_BRDF_ALPHA_TEXELS - 1.0)) / ENV_BRDF_ALPHA_TEXELS)).rg;
    return pre * (f0 * ab.x + ab.y) * uEnvIntensity;
}
