"""The alpha/beta weight schedule of FT-A*'s heuristic (paper eq. 23-26), read as continuous ramps.

The paper's eq. 25 and 26 are garbled: eq. 25's middle branch evaluates to
``(alpha_i + alpha_0)/2`` at ``omega_l`` (not ``alpha_0``) and its last branch
jumps to ``0.5 alpha_0``; the cases of eq. 26 overlap (``omega >= omega_s`` and
``omega < omega_u`` both hold in the middle) and its first branch names a
``beta_l`` that is never defined.  What the text says unambiguously is:

* near the goal / in dense water (small omega) the potential weight is the base
  ``alpha_0`` and the distance weight the base ``beta_0``;
* far from the goal in open water (large omega) the distance weight rises to
  ``beta_u`` and the potential weight moves to ``alpha_i`` ("alpha < beta");
* ``omega_l, omega_i`` bound alpha's transition, ``omega_s, omega_u`` beta's.

So we use continuous piecewise-linear ramps (docs/fields.md, figure
``docs/img/weights.png``)::

    alpha(w) = alpha_0                    for w <= omega_l
             = linear alpha_0 -> alpha_i  for omega_l < w < omega_i
             = alpha_i                    for w >= omega_i
    beta(w)  = beta_0 ... beta_u over [omega_s, omega_u] likewise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WeightSchedule:
    """Parameters of eq. 25-26 (dimensionless).

    Defaults: potential weight 2.0 near the goal falling to 1.0 far from it;
    distance weight 1.0 near the goal rising to 1.2 far away (alpha < beta in
    open water, as §3.2.2 asks).
    """

    alpha_0: float = 2.0
    alpha_i: float = 1.0
    omega_l: float = 0.2
    omega_i: float = 0.6
    beta_0: float = 1.0
    beta_u: float = 1.2
    omega_s: float = 0.2
    omega_u: float = 0.6

    def __post_init__(self):
        if not (0 <= self.omega_l < self.omega_i):
            raise ValueError(f"need 0 <= omega_l < omega_i (got {self.omega_l}, {self.omega_i})")
        if not (0 <= self.omega_s < self.omega_u):
            raise ValueError(f"need 0 <= omega_s < omega_u (got {self.omega_s}, {self.omega_u})")
        for k in ("alpha_0", "alpha_i", "beta_0", "beta_u"):
            if getattr(self, k) < 0:
                raise ValueError(f"{k} must be >= 0 (got {getattr(self, k)})")

    @staticmethod
    def _ramp(w, near, far, lo, hi):
        w = np.asarray(w, dtype=np.float64)
        t = np.clip((w - lo) / (hi - lo), 0.0, 1.0)
        return near + (far - near) * t

    def alpha(self, omega):
        """Potential weight alpha(omega), eq. 25 (continuous reading)."""
        return self._ramp(omega, self.alpha_0, self.alpha_i, self.omega_l, self.omega_i)

    def beta(self, omega):
        """Distance weight beta(omega), eq. 26 (continuous reading)."""
        return self._ramp(omega, self.beta_0, self.beta_u, self.omega_s, self.omega_u)

    def kernel_params(self, w_pot: float, w_dist: float, d_max_m: float, e_goal: float) -> np.ndarray:
        """The 12-value parameter vector of the kernel's ``COST_PAPER`` mode."""
        return np.array([w_pot, w_dist, self.alpha_0, self.alpha_i, self.omega_l, self.omega_i,
                         self.beta_0, self.beta_u, self.omega_s, self.omega_u, d_max_m, e_goal], dtype=np.float64)
