"""A seeded irregular sea and its first-order loads on the boat (docs/model.md, "Waves").

Sea: long-crested, deep water, the JONSWAP spectrum (``gamma = 1``: Pierson-Moskowitz) in the
DNV-RP-C205 form (Eq. 3.5.5.4)::

    S(w) = A_g 5/16 Hs^2 w_p^4 w^-5 exp(-5/4 (w / w_p)^-4) gamma^exp(-(w - w_p)^2 / (2 s^2 w_p^2))

with ``w_p = 2 pi / Tp``, ``s = 0.07`` (``w <= w_p``) or 0.09, ``A_g = 1 - 0.287 ln(gamma)``.
It is cut into ``components`` bins of equal width over ``[w_lo, w_hi] w_p``; each component
has a seeded frequency drawn inside its bin, a seeded phase and the amplitude
``a_i = sqrt(2 S(w_i) dw)``, rescaled so that ``sum a_i^2 / 2 = Hs^2 / 16`` (the spectrum's
variance, whatever the cut). The elevation at the boat's position over ground is::

    eta(t, x, y) = sum_i a_i cos(w_i t - k_i (x cos(theta) + y sin(theta)) + eps_i),

``k_i = w_i^2 / g``, ``theta = from + pi`` the direction the waves travel.

Loads (a Froude-Krylov-like, quasi-static model of a small floating body, per control sample
at the boat's position and heading): the pressure gradient of a wave accelerates the water
horizontally by ``-g grad(eta)`` at the surface, and the upright of a floating body follows the
surface normal. With ``s_y`` the wave slope across the hull (``grad(eta)`` along the body y
axis) averaged over the hull length ``L`` (the factor ``sinc(k L cos(b) / 2)`` of a wave at
``b`` off the bow) and ``c_y`` its derivative along the hull::

    Y_w = -C_Y m g s_y                 (sway, N; downhill)
    K_w = -C_K m g GM s_y              (roll, N m; the righting moment about the wave normal)
    N_w = -C_N m g (L^2 / 12) c_y      (yaw, N m; the sway load's moment along the hull)

``m`` the mass, ``GM`` the metacentric height of :class:`~sailnmpc.model.params.BoatParams`.
Left out: heave, pitch and surge; radiation (frequency-dependent added mass and damping) and
diffraction beyond the coefficients; the orbital velocity in the keel's and rudder's flow;
the reduction with depth (Smith effect) beyond ``C_Y``, ``C_K``; second-order drift forces;
short-crested (spread) seas. The loads are the plant's input only: the NMPC does not predict
them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sailnmpc.core.settings import setting
from sailnmpc.core.types import WaveLoads
from sailnmpc.model.params import BoatParams


@dataclass(frozen=True)
class SeaState:
    """An irregular sea (SI units, radians).

    Attributes
    ----------
    significant_height_m : significant wave height Hs (m), 4 sqrt(m0).
    peak_period_s : peak period Tp (s).
    from_rad : direction the waves come *from* (rad, clockwise from north, like the wind).
    gamma : JONSWAP peak enhancement (1: Pierson-Moskowitz; DNV: 1-7).
    components : number of frequency components.
    band_low, band_high : the frequency band, in multiples of the peak frequency.
    hull_length_m : hull length L over which the slope is averaged (m; the Seagull's 3.4 m).
    sway_coeff, roll_coeff, yaw_coeff : C_Y, C_K, C_N of the module docstring.
    """

    significant_height_m: float = setting(0.3, ge=0.0, le=20.0)
    peak_period_s: float = setting(3.0, gt=0.0, le=30.0)
    from_rad: float = setting(0.0)
    gamma: float = setting(3.3, ge=1.0, le=10.0)
    components: int = setting(200, ge=1, le=5000)
    band_low: float = setting(0.5, gt=0.0, le=1.0)
    band_high: float = setting(3.0, ge=1.0, le=20.0)
    hull_length_m: float = setting(3.4, gt=0.0)
    sway_coeff: float = setting(1.0, ge=0.0, le=10.0)
    roll_coeff: float = setting(1.0, ge=0.0, le=10.0)
    yaw_coeff: float = setting(1.0, ge=0.0, le=10.0)


def jonswap(omega: np.ndarray, hs_m: float, tp_s: float, gamma: float) -> np.ndarray:
    """JONSWAP spectral density S(w) (m^2 s/rad) at the angular frequencies ``omega``
    (rad/s > 0), DNV-RP-C205 Eq. 3.5.5.4 (module docstring); ``gamma = 1``: Pierson-Moskowitz."""
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * math.pi / tp_s
    sigma = np.where(w <= wp, 0.07, 0.09)
    pm = 5.0 / 16.0 * hs_m**2 * wp**4 * w**-5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
    peak = gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))
    return (1.0 - 0.287 * math.log(gamma)) * pm * peak


class IrregularSea:
    """The seeded component sum of a :class:`SeaState` and its loads (module docstring).

    Parameters
    ----------
    sea : SeaState
    seed : int
        The components' frequencies and phases depend only on it.
    gravity_mps2 : float
        g for the deep-water dispersion k = w^2 / g.
    """

    def __init__(self, sea: SeaState, seed: int, gravity_mps2: float = 9.81) -> None:
        self.sea = sea
        self.seed = int(seed)
        n = sea.components
        wp = 2.0 * math.pi / sea.peak_period_s
        edges = np.linspace(sea.band_low * wp, sea.band_high * wp, n + 1)
        dw = edges[1] - edges[0]
        rng = np.random.default_rng([self.seed, 17])
        self.omega = edges[:-1] + dw * rng.uniform(0.0, 1.0, n)
        self.phase = rng.uniform(0.0, 2.0 * math.pi, n)
        amp = np.sqrt(2.0 * jonswap(self.omega, 1.0, sea.peak_period_s, sea.gamma) * dw)
        variance = sea.significant_height_m**2 / 16.0
        total = float(np.sum(amp**2) / 2.0)
        self.amplitude = amp * math.sqrt(variance / total) if total > 0.0 else amp * 0.0
        self.wavenumber = self.omega**2 / gravity_mps2
        self.travel_rad = sea.from_rad + math.pi
        self._dir = (math.cos(self.travel_rad), math.sin(self.travel_rad))

    def _phases(self, t: float, x: float, y: float) -> np.ndarray:
        along = x * self._dir[0] + y * self._dir[1]
        return self.omega * t - self.wavenumber * along + self.phase

    def elevation(self, t: float, x: float = 0.0, y: float = 0.0) -> float:
        """Surface elevation eta (m, up) at time ``t`` (s) and position ``(x, y)`` (m)."""
        return float(np.dot(self.amplitude, np.cos(self._phases(t, x, y))))

    def loads(self, t: float, x: float, y: float, psi: float, bp: BoatParams) -> WaveLoads:
        """First-order sway force (N), roll and yaw moments (N m) on a boat at ``(x, y)``
        (m, over ground) heading ``psi`` (rad) at ``t`` (s); module docstring."""
        sea = self.sea
        off_bow = self.travel_rad - psi
        ca, sa = math.cos(off_bow), math.sin(off_bow)
        ph = self._phases(t, x, y)
        half = 0.5 * self.wavenumber * sea.hull_length_m * ca
        sinc = np.sinc(half / math.pi)  # sin(z) / z, hull-length average
        ak = self.amplitude * self.wavenumber * sinc
        # eta = sum a cos(ph): grad eta = sum a k sin(ph) (travel direction); along the hull
        # x_b the phase falls by k cos(b) per metre
        slope_y = float(np.dot(ak, np.sin(ph))) * sa
        curve_y = -float(np.dot(ak * self.wavenumber, np.cos(ph))) * sa * ca
        mg = bp.mass_kg * bp.gravity_mps2
        length = sea.hull_length_m
        return WaveLoads(
            sway_n=-sea.sway_coeff * mg * slope_y,
            roll_nm=-sea.roll_coeff * mg * bp.gm_t_m * slope_y,
            yaw_nm=-sea.yaw_coeff * mg * length * length / 12.0 * curve_y,
        )
