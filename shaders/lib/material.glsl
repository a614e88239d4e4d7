// Material uniforms (shaders/README.md). Roughnesses are per tangent axis (u, v).
uniform vec2 uRoughness;            // alpha_g, global Beckmann roughness
uniform vec2 uMicroRoughness;       // alpha_l, microdetail roughness, < alpha_g per axis
uniform float uDensity;             // N_mu, microdetails per unit of texture area
uniform float uDensityRandomization;// sigma of the per-cell log-normal density factor
uniform float uMaxAnisotropy;       // longest over shortest footprint axis sampled
uniform vec3 uF0;                   // Schlick reflectance at normal incidence
uniform vec3 uDiffuse;              // Lambertian albedo under the glints (0: none)
