"""Rigid-wheel terramechanics: Bekker pressure-sinkage, Janosi-Hanamoto shear, Wong-Reece stress
distribution, integrated into vertical load, drawbar pull and driving torque.

Model (angles measured from the vertical through the wheel axle, positive towards the front):

* Entry angle from sinkage ``z``: ``theta_1 = arccos(1 - z / r)``; exit angle ``theta_2`` (0 by
  default: no rebound behind the wheel).
* Angle of maximum normal stress (Wong & Reece 1967): ``theta_m = (a0 + a1 * s) * theta_1``.
* Normal stress, Bekker pressure-sinkage law applied along the rim (Wong & Reece 1967)::

      sigma_1(theta) = (kc / b + kphi) * r**n * (cos(theta) - cos(theta_1))**n        theta_m <= theta <= theta_1
      sigma_2(theta) = (kc / b + kphi) * r**n * (cos(theta_1 - (theta - theta_2) / (theta_m - theta_2)
                                                  * (theta_1 - theta_m)) - cos(theta_1))**n   theta_2 <= theta < theta_m

* Slip-sinkage (Ishigami, Miwa, Nagatani & Yoshida 2007): the sinkage exponent grows with slip,
  ``n = n0 + n1 * |s|``, so a slipping wheel sinks deeper under the same load.
* Shear displacement along the rim: ``j(theta) = r * ((theta_1 - theta) - (1 - s) * (sin(theta_1) - sin(theta)))``;
  shear stress (Janosi & Hanamoto 1961) ``tau = (c + sigma * tan(phi)) * (1 - exp(-j / K))``.
* Resultants (Wong 2001, *Theory of Ground Vehicles*, ch. 2)::

      W  = r b  int (sigma cos(theta) + tau sin(theta)) dtheta        vertical load carried
      DP = r b  int (tau cos(theta) - sigma sin(theta)) dtheta        drawbar pull
      T  = r^2 b int tau dtheta                                       driving torque

Grousers are represented by an effective shearing radius ``r + grouser_height`` in the shear
terms (the grouser tips shear the soil), a common first-order approximation.

Everything is vectorised with numpy: :func:`wheel_forces` evaluates whole (slip, sinkage) grids at
once, and :class:`ForceTable` precomputes them so the simulator's time loop only interpolates.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from workbench.errors import ConfigError

GRAVITY = 9.81  # m/s^2, Earth: the MIT testbed is on Earth


@dataclass(frozen=True)
class Soil:
    """Bekker / Janosi-Hanamoto soil parameters (SI units).

    Parameters
    ----------
    kc : float
        Cohesive modulus of deformation, N/m^(n+1).
    kphi : float
        Frictional modulus of deformation, N/m^(n+2).
    n0 : float
        Static sinkage exponent (dimensionless).
    n1 : float
        Slip-sinkage coefficient, ``n = n0 + n1 |s|`` (Ishigami et al. 2007).
    c : float
        Cohesion, Pa.
    phi_deg : float
        Internal friction angle, degrees.
    K : float
        Shear deformation modulus, m.
    density : float
        Bulk density, kg/m^3 (for the bulldozing resistance of an excavating wheel).
    name : str
        Label for reports.
    """

    kc: float
    kphi: float
    n0: float
    n1: float
    c: float
    phi_deg: float
    K: float
    density: float = 1500.0
    name: str = "custom"

    @property
    def tan_phi(self) -> float:
        return float(np.tan(np.radians(self.phi_deg)))

    def scaled(self, **factors: float) -> Soil:
        """Return a copy with the named parameters multiplied by the given factors."""
        return replace(self, **{k: getattr(self, k) * v for k, v in factors.items()})


# JLU Mars-2 simulant, paper 002 Table 1 (kc 15.69 kPa m^-(n+1), kphi 983.36 kPa m^-(n+2),
# n 1.023, c 0.609 kPa, phi 37.2 deg, K 0.019 m). n1 is not in the table: 0.3 is within the range
# Ishigami et al. (2007) identified for dry lunar/Martian simulants.
JLU_MARS2 = Soil(kc=15.69e3, kphi=983.36e3, n0=1.023, n1=0.3, c=609.0, phi_deg=37.2, K=0.019,
                 density=1500.0, name="JLU Mars-2")
# Dry sand (Wong 2001, Table 2.3 "dry sand"), slip-sinkage coefficient as above.
DRY_SAND = Soil(kc=0.99e3, kphi=1528.43e3, n0=1.1, n1=0.3, c=1040.0, phi_deg=28.0, K=0.025,
                density=1600.0, name="dry sand")
# Lunar regolith simulant in the range used by Ishigami et al. (2007) (Toyoura-like).
LUNAR_SIMULANT = Soil(kc=1.37e3, kphi=814.0e3, n0=1.0, n1=0.4, c=170.0, phi_deg=35.0, K=0.018,
                      density=1600.0, name="lunar simulant")

SOILS: dict[str, Soil] = {"jlu_mars2": JLU_MARS2, "dry_sand": DRY_SAND, "lunar_simulant": LUNAR_SIMULANT}


def get_soil(name: str | Soil) -> Soil:
    """Look a soil up by name (``jlu_mars2``, ``dry_sand``, ``lunar_simulant``) or pass one through."""
    if isinstance(name, Soil):
        return name
    try:
        return SOILS[name]
    except KeyError:
        raise ConfigError(f"unknown soil {name!r}; allowed values: {sorted(SOILS)}", location="soil") from None


@dataclass(frozen=True)
class Wheel:
    """Rigid grousered wheel. Defaults: MSL-like wheel (radius 0.25 m, width 0.40 m, 24 grousers of 7.5 mm)."""

    radius: float = 0.25
    width: float = 0.40
    grouser_count: int = 24
    grouser_height: float = 0.0075
    # Wong-Reece theta_m coefficients (Wong & Reece 1967 report a0 ~ 0.4, a1 ~ 0.15-0.3).
    a0: float = 0.4
    a1: float = 0.2
    # Exit angle as a fraction of the entry angle (0: no rebound).
    exit_ratio: float = 0.0

    def __post_init__(self) -> None:
        if self.radius <= 0 or self.width <= 0:
            raise ConfigError(f"wheel radius and width must be > 0, got {self.radius}, {self.width}",
                              location="wheel")
        if self.grouser_count < 0 or self.grouser_height < 0:
            raise ConfigError("grouser_count and grouser_height must be >= 0", location="wheel")


def bekker_static_sinkage(load: float, wheel: Wheel, soil: Soil) -> float:
    """Closed-form static sinkage of a rigid wheel (Bekker 1969).

    Assumes the pressure under the wheel follows ``p = (kc/b + kphi) z^n`` and approximates the
    contact chord by ``sqrt(2 r z)``, giving

    .. math:: z_0 = \\left(\\frac{3 W}{(3 - n)(k_c / b + k_\\varphi)\\, b \\sqrt{2 r}}\\right)^{2 / (2 n + 1)}

    Parameters
    ----------
    load : float
        Vertical load W, N.
    wheel, soil : Wheel, Soil

    Returns
    -------
    float
        Sinkage z0 in m.
    """
    n = soil.n0
    k = soil.kc / wheel.width + soil.kphi
    return float((3.0 * load / ((3.0 - n) * k * wheel.width * np.sqrt(2.0 * wheel.radius))) ** (2.0 / (2.0 * n + 1.0)))


def wheel_forces(slip: np.ndarray | float, sinkage: np.ndarray | float, wheel: Wheel, soil: Soil,
                 n_theta: int = 96) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wong-Reece vertical load, drawbar pull and driving torque for given slip and sinkage.

    Parameters
    ----------
    slip : array_like
        Slip ratio ``s = 1 - v / (r omega)`` in [0, 1] (driving); broadcast against ``sinkage``.
    sinkage : array_like
        Sinkage z in m, 0 < z < r.
    wheel, soil : Wheel, Soil
    n_theta : int
        Trapezoid-rule points over the contact arc [theta_2, theta_1].

    Returns
    -------
    W, DP, T : ndarray
        Vertical load (N), drawbar pull (N, positive = forward thrust exceeding compaction
        resistance) and driving torque (N m), with the broadcast shape of the inputs.

    Notes
    -----
    Equations in the module docstring: Bekker normal stress with the Wong & Reece (1967) front/rear
    distribution, Janosi-Hanamoto shear with the Wong-Reece shear displacement, slip-dependent
    sinkage exponent of Ishigami et al. (2007).
    """
    s, z = np.broadcast_arrays(np.asarray(slip, dtype=float), np.asarray(sinkage, dtype=float))
    r, b = wheel.radius, wheel.width
    z = np.clip(z, 1e-6, 0.95 * r)
    theta1 = np.arccos(1.0 - z / r)
    theta2 = -wheel.exit_ratio * theta1
    theta_m = (wheel.a0 + wheel.a1 * np.abs(s)) * theta1
    n = soil.n0 + soil.n1 * np.abs(s)
    k = (soil.kc / b + soil.kphi) * r ** n

    u = np.linspace(0.0, 1.0, n_theta)
    shape = s.shape + (1,)
    th1, th2, thm = theta1.reshape(shape), theta2.reshape(shape), theta_m.reshape(shape)
    theta = th2 + (th1 - th2) * u  # (..., n_theta)
    kk, nn, ss = k.reshape(shape), n.reshape(shape), s.reshape(shape)

    front = theta >= thm
    # Rear region maps theta in [theta_2, theta_m] onto an equivalent front angle (Wong & Reece 1967).
    theta_eq = np.where(front, theta, th1 - (theta - th2) / np.maximum(thm - th2, 1e-12) * (th1 - thm))
    sigma = kk * np.clip(np.cos(theta_eq) - np.cos(th1), 0.0, None) ** nn

    r_shear = r + wheel.grouser_height
    j = r_shear * ((th1 - theta) - (1.0 - ss) * (np.sin(th1) - np.sin(theta)))
    tau = (soil.c + sigma * soil.tan_phi) * (1.0 - np.exp(-np.clip(j, 0.0, None) / soil.K))

    dtheta = (th1 - th2)[..., 0] / (n_theta - 1)

    def integrate(f: np.ndarray) -> np.ndarray:
        return (f[..., 1:] + f[..., :-1]).sum(axis=-1) * 0.5 * dtheta

    W = r * b * integrate(sigma * np.cos(theta) + tau * np.sin(theta))
    DP = r * b * integrate(tau * np.cos(theta) - sigma * np.sin(theta))
    T = r_shear * r * b * integrate(tau)
    return W, DP, T


def bulldozing_resistance(depth: np.ndarray | float, wheel: Wheel, soil: Soil) -> np.ndarray:
    """Passive-earth resistance of the soil heaped in front of an excavating wheel.

    Rankine passive pressure on a blade of height ``h`` and width ``b`` (Bekker 1956; Wong 2001 sec. 2.6):
    ``R = b (0.5 gamma h^2 K_p + 2 c h sqrt(K_p))`` with ``K_p = tan^2(45 deg + phi / 2)``.

    Parameters
    ----------
    depth : array_like
        Height of the soil face the wheel pushes (m); in the simulator, the excavated depth.
    """
    h = np.clip(np.asarray(depth, dtype=float), 0.0, None)
    kp = np.tan(np.radians(45.0 + soil.phi_deg / 2.0)) ** 2
    gamma = soil.density * GRAVITY
    return wheel.width * (0.5 * gamma * h ** 2 * kp + 2.0 * soil.c * h * np.sqrt(kp))


@dataclass(frozen=True)
class ForceTable:
    """Precomputed Wong-Reece forces on a uniform (slip, sinkage) grid, plus the inverse load table.

    ``W, DP, T`` have shape ``(len(slip), len(sinkage))``; ``z_eq`` has shape
    ``(len(slip), len(load))`` and holds the sinkage at which the vertical load balance
    ``W(s, z) = load`` is met (the static sinkage under slip-sinkage).
    """

    slip: np.ndarray
    sinkage: np.ndarray
    load: np.ndarray
    W: np.ndarray
    DP: np.ndarray
    T: np.ndarray
    z_eq: np.ndarray

    @classmethod
    def build(cls, wheel: Wheel, soil: Soil, *, n_slip: int = 41, n_sinkage: int = 120,
              max_sinkage: float | None = None, max_load: float = 600.0, n_load: int = 60) -> ForceTable:
        """Evaluate :func:`wheel_forces` on the grid (one vectorised call) and invert ``W(z)`` per slip."""
        max_sinkage = max_sinkage if max_sinkage is not None else 0.6 * wheel.radius
        slip = np.linspace(0.0, 1.0, n_slip)
        sinkage = np.linspace(max_sinkage / n_sinkage, max_sinkage, n_sinkage)
        W, DP, T = wheel_forces(slip[:, None], sinkage[None, :], wheel, soil)
        load = np.linspace(0.0, max_load, n_load)
        # W increases monotonically with z for fixed slip, so the balance inverts by interpolation.
        Wm = np.maximum.accumulate(W, axis=1)
        z_eq = np.stack([np.interp(load, Wm[i], sinkage) for i in range(n_slip)])
        return cls(slip, sinkage, load, W, DP, T, z_eq)

    def sinkage_for(self, slip: np.ndarray | float, load: np.ndarray | float) -> np.ndarray:
        """Equilibrium sinkage (m) for slip in [0, 1] and vertical load (N), bilinear interpolation."""
        return _bilinear(self.slip, self.load, self.z_eq, slip, load)

    def forces(self, slip: np.ndarray | float, sinkage: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Drawbar pull (N) and torque (N m) at (slip, sinkage), bilinear interpolation."""
        return (_bilinear(self.slip, self.sinkage, self.DP, slip, sinkage),
                _bilinear(self.slip, self.sinkage, self.T, slip, sinkage))


def _bilinear(xg: np.ndarray, yg: np.ndarray, table: np.ndarray, x, y) -> np.ndarray:
    """Bilinear interpolation on a uniform grid, clamped at the edges."""
    x = np.clip(np.asarray(x, dtype=float), xg[0], xg[-1])
    y = np.clip(np.asarray(y, dtype=float), yg[0], yg[-1])
    fx = (x - xg[0]) / (xg[1] - xg[0])
    fy = (y - yg[0]) / (yg[1] - yg[0])
    i = np.minimum(fx.astype(int), len(xg) - 2)
    j = np.minimum(fy.astype(int), len(yg) - 2)
    ax, ay = fx - i, fy - j
    return ((1 - ax) * (1 - ay) * table[i, j] + ax * (1 - ay) * table[i + 1, j]
            + (1 - ax) * ay * table[i, j + 1] + ax * ay * table[i + 1, j + 1])
