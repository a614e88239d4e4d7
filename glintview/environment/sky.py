"""A built-in daylight sky: Preetham, Shirley and Smits, "A Practical Analytic Model for Daylight"
(SIGGRAPH 1999), as an equirectangular radiance image (glintview/environment/equirect.py).

The sky's luminance Y and chromaticity x, y in a direction at polar angle t
from the zenith and angle g from the sun (the sun at polar angle ts) are each
``zenith * F(t, g) / F(0, ts)`` with Perez et al.'s function (paper eq. 3)

    F(t, g) = (1 + A exp(B / cos t)) (1 + C exp(D g) + E cos^2 g),

A..E linear in the turbidity T (paper appendix A.2), the zenith luminance
``(4.0453 T - 4.9710) tan(chi) - 0.2155 T + 2.4192``, chi = (4/9 - T/120)(pi - 2 ts),
and the zenith chromaticities cubic in ts, quadratic in T (appendix A.2's
matrices). Yxy goes to CIE XYZ and then to linear Rec. 709 / sRGB primaries.

The sun disk is not in the image: the scene's light is the sun (glints and
direct light). The image is scaled so that the sky's irradiance on an
upward-facing horizontal surface has luminance 1 (the caller multiplies by
``environment.intensity``). Below the horizon is a plain ground, grey with
albedo ``GROUND_ALBEDO`` = 0.2 (a neutral average of soil, grass and
pavement, so it tints no body), lit by that same sky and by the sun: a
uniform radiance 0.2 / pi (1 + SUN_OVER_SKY sin h), SUN_OVER_SKY = 6 the sun's
irradiance at normal incidence over the sky's on a level surface (clear
days: about 900 over 100 to 150 W/m^2; the shipped scenes' light.intensity
over environment.intensity is 5 to 6), so the ground seen past a scene's
edge is not a black band under a bright sun. The model holds for the sun above the horizon; below it
the sky of a sun on the horizon is dimmed by ``10^(h / 3 degrees)``
(h < 0 the sun's elevation, about the fall of twilight illuminance, some two
decades by the end of civil twilight at -6 degrees), never below 1e-6, so
the sky stays finite, positive and continuous through sunset.
"""

from __future__ import annotations

import numpy as np

from glintview.environment import equirect

DEFAULT_TURBIDITY = 3.0  # a clear sky (Preetham et al.: 2 very clear, 6 hazy)
TURBIDITY_RANGE = (1.7, 10.0)  # where the fit's zenith luminance and chromaticities stay positive and sane
GROUND_ALBEDO = 0.2
SUN_OVER_SKY = 6.0
SIZE = (256, 512)  # rows, columns: the sky is smooth; 0.7 degrees a texel

# Perez coefficients: (slope in T, constant) for A..E; appendix A.2
_PEREZ = {
    "Y": ((0.1787, -1.4630), (-0.3554, 0.4275), (-0.0227, 5.3251), (0.1206, -2.5771), (-0.0670, 0.3703)),
    "x": ((-0.0193, -0.2592), (-0.0665, 0.0008), (-0.0004, 0.2125), (-0.0641, -0.8989), (-0.0033, 0.0452)),
    "y": ((-0.0167, -0.2608), (-0.0950, 0.0092), (-0.0079, 0.2102), (-0.0441, -1.6537), (-0.0109, 0.0529)),
}
# zenith chromaticity: [T^2, T, 1] M [ts^3, ts^2, ts, 1]
_ZENITH_X = np.array([[0.00166, -0.00375, 0.00209, 0.0], [-0.02903, 0.06377, -0.03202, 0.00394],
                      [0.11693, -0.21196, 0.06052, 0.25886]])
_ZENITH_Y = np.array([[0.00275, -0.00610, 0.00317, 0.0], [-0.04214, 0.08970, -0.04153, 0.00516],
                      [0.15346, -0.26756, 0.06670, 0.26688]])
# CIE XYZ to linear sRGB (IEC 61966-2-1)
_XYZ_TO_RGB = np.array([[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]])
_LUMA = np.array([0.2126, 0.7152, 0.0722])


def _perez(coeffs, turbidity, cos_t, gamma):
    a, b, c, d, e = (s * turbidity + k for s, k in coeffs)
    return (1.0 + a * np.exp(b / cos_t)) * (1.0 + c * np.exp(d * gamma) + e * np.cos(gamma) ** 2)


def twilight_factor(elevation: float) -> float:
    """1 with the sun up; 10^(h / 3 deg) below the horizon (h in radians here), at least 1e-6."""
    if elevation >= 0.0:
        return 1.0
    return max(10.0 ** (np.degrees(elevation) / 3.0), 1e-6)


def sky(sun_direction, turbidity: float = DEFAULT_TURBIDITY, size: tuple[int, int] = SIZE) -> np.ndarray:
    """The (H, W, 3) float32 equirectangular radiance of the sky for a sun toward ``sun_direction`` (world)."""
    s = np.asarray(sun_direction, dtype=np.float64)
    norm = np.linalg.norm(s)
    if not np.isfinite(norm) or norm == 0.0:
        raise ValueError(f"sun direction {tuple(s)}: expected a finite non-zero vector")
    s = s / norm
    if not TURBIDITY_RANGE[0] <= turbidity <= TURBIDITY_RANGE[1]:
        raise ValueError(f"turbidity {turbidity}: expected {TURBIDITY_RANGE[0]} to {TURBIDITY_RANGE[1]}")
    elevation = float(np.arcsin(np.clip(s[2], -1.0, 1.0)))
    if elevation < 0.0:  # the model's sky of a sun on the horizon, at the same azimuth
        s = np.array([s[0], s[1], 0.0])
        s = s / np.linalg.norm(s) if np.linalg.norm(s) > 0 else np.array([1.0, 0.0, 0.0])
    ts = float(np.arccos(np.clip(s[2], -1.0, 1.0)))
    h, w = size
    d = equirect.directions(h, w)
    up = d[:h // 2]  # H even: the horizon is a row edge
    cos_t = np.maximum(up[..., 2], 1e-4)
    gamma = np.arccos(np.clip(up @ s, -1.0, 1.0))
    T = turbidity
    chi = (4.0 / 9.0 - T / 120.0) * (np.pi - 2.0 * ts)
    zen = {"Y": (4.0453 * T - 4.9710) * np.tan(chi) - 0.2155 * T + 2.4192,
           "x": np.array([T * T, T, 1.0]) @ _ZENITH_X @ np.array([ts ** 3, ts ** 2, ts, 1.0]),
           "y": np.array([T * T, T, 1.0]) @ _ZENITH_Y @ np.array([ts ** 3, ts ** 2, ts, 1.0])}
    val = {k: zen[k] * _perez(_PEREZ[k], T, cos_t, gamma) / _perez(_PEREZ[k], T, 1.0, ts) for k in zen}
    Y, x, y = val["Y"], val["x"], val["y"]
    xyz = np.stack([x * Y / y, Y, (1.0 - x - y) * Y / y], axis=-1)
    rgb = np.maximum(xyz @ _XYZ_TO_RGB.T, 0.0)
    # irradiance of the upper hemisphere on +z: sum L * integral of cos t over each texel (exact per texel)
    c = equirect.row_edges(h)[: h // 2 + 1]
    cos_weight = (2.0 * np.pi / w) * (c[:-1] ** 2 - c[1:] ** 2) / 2.0
    e_up = float(((rgb @ _LUMA) * cos_weight[:, None]).sum())
    rgb *= twilight_factor(elevation) / e_up
    sun = SUN_OVER_SKY * max(float(s[2]), 0.0)
    ground = np.full((h - h // 2, w, 3), GROUND_ALBEDO / np.pi * (1.0 + sun) * twilight_factor(elevation))
    return np.concatenate([rgb, ground], axis=0).astype(np.float32)


def horizontal_irradiance(img: np.ndarray) -> np.ndarray:
    """RGB irradiance on an upward-facing horizontal surface (exact per texel: sum L * integral of max(cos t, 0))."""
    h, w = img.shape[:2]
    c = np.maximum(equirect.row_edges(h), 0.0)
    cos_weight = (2.0 * np.pi / w) * (c[:-1] ** 2 - c[1:] ** 2) / 2.0
    return np.einsum("rwc,r->c", img.astype(np.float64), cos_weight)


LUMA = _LUMA
