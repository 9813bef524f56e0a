"""The PX-210 of Xu et al. (2024): its parameters and their derivation from a scaled REMUS 100.

The paper gives only the mass (70 kg) and the speed range (0-4 kn).  Every other
coefficient is evaluated from its physical formula on a REMUS 100 hull scaled
to 70 kg at equal density; the table with formulas and sources is in
``docs/vehicle.md`` section 3.
"""

from __future__ import annotations

import math

from ..errors import InputError
from .model import AUV4DOF, KNOT_M_S

#: Sea-water density used for every derived coefficient (Fossen's simulator value), kg/m^3.
RHO_SEAWATER = 1026.0
#: Reference vehicle: REMUS 100 as modelled in Fossen's Python Vehicle Simulator
#: (``remus100.py``: L = 1.6 m, D = 0.19 m, 31.9 kg).
REF_LENGTH_M = 1.6
REF_DIAMETER_M = 0.19
REF_MASS_KG = 31.9
PX210_MASS_KG = 70.0
#: Axial drag coefficient on frontal area (REMUS, Prestero 2001 / Sgarioto 2006 coefficient set).
CD_AXIAL = 0.2
#: 2-D cross-flow drag coefficient of a circular section (Hoerner 1965; Fossen's ``Hoerner(B, 2T)`` at B/2T = 0.5).
CD_CROSSFLOW = 1.2
#: Low-speed linear-damping time constants (Fossen ``remus100.py``): surge, sway, heave, yaw.
T_SURGE_S, T_SWAY_S, T_HEAVE_S, T_YAW_S = 20.0, 20.0, 20.0, 5.0
#: Tail rudder of Fossen's REMUS model: area 0.10 x 0.05 m^2 (scaled by lambda^2), C_L,delta = 0.5, +-30 deg, at x = -L/2.
RUDDER_AREA_REF_M2 = 0.10 * 0.05
RUDDER_CL_DELTA = 0.5
RUDDER_MAX_RAD = math.radians(30.0)
PX210_MAX_SPEED_M_S = 4.0 * KNOT_M_S
PX210_CRUISE_SPEED_M_S = 3.0 * KNOT_M_S
#: Reverse thrust of a fixed-pitch propeller, fraction of forward (assumption, docs/vehicle.md).
REVERSE_THRUST_FRACTION = 0.5
#: Heave (and, fully actuated, sway) authority: two thrusters rated like the main one (assumption).
AUX_THRUST_FACTOR = 2.0


def _lamb_k_factors(a: float, b: float) -> tuple[float, float, float]:
    """Lamb's k-factors (k1, k2, k') of a prolate spheroid, semi-axes a > b (Fossen 2021, sec. 8.4.2)."""
    e = math.sqrt(1.0 - (b / a) ** 2)
    lg = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * lg - e)
    beta0 = 1.0 / e**2 - (1.0 - e * e) / (2.0 * e**3) * lg
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (beta0 - alpha0)))
    return k1, k2, kp


def px210(actuation: str = "under", added_mass: bool = False, **overrides) -> AUV4DOF:
    """The PX-210 of Xu et al. (2024): 70 kg, 0-4 kn; other coefficients from a scaled REMUS 100.

    Parameters
    ----------
    actuation : {"under", "full"}
        ``"under"``: torpedo, no sway thrust (``T_v_max = 0``).  ``"full"``: two
        lateral thrusters, ``T_v_max = 2 T_u_max``.
    added_mass : bool
        ``False`` (default) keeps the paper's M (eq. 5, no added mass).  ``True``
        adds Lamb's prolate-spheroid added mass (Fossen 2021, sec. 8.4.2) to M
        and to the surge/sway Coriolis terms (the Munk moment is left out, as
        in Fossen's ``remus100.py``).
    **overrides
        Any :class:`AUV4DOF` field.
    """
    if actuation not in ("under", "full"):
        raise InputError("vehicle.actuation", f"must be 'under' or 'full', got {actuation!r}")
    if not isinstance(added_mass, bool):
        raise InputError("vehicle.added_mass", f"must be true or false, got {added_mass!r}")
    rho = RHO_SEAWATER
    m = PX210_MASS_KG
    lam = (m / REF_MASS_KG) ** (1.0 / 3.0)  # geometric scale, mass ~ L^3
    L = REF_LENGTH_M * lam
    D = REF_DIAMETER_M * lam
    a, b = L / 2.0, D / 2.0
    Iz = m * (a * a + b * b) / 5.0  # prolate spheroid of mass m (Fossen remus100.py)
    # damping (positive entries of D(nu), eq. 7)
    X_uu = 0.5 * rho * CD_AXIAL * math.pi * b * b
    Y_vv = 0.5 * rho * CD_CROSSFLOW * D * L  # strip theory, uniform circular section
    N_rr = 0.5 * rho * CD_CROSSFLOW * D * L**4 / 32.0  # int |x|^3 dx over [-L/2, L/2]
    X_u = m / T_SURGE_S
    Y_v = m / T_SWAY_S
    Z_w = m / T_HEAVE_S
    N_r = Iz / T_YAW_S
    # thrust: T_u_max makes the steady straight-line speed exactly 4 kn
    U = PX210_MAX_SPEED_M_S
    T_u_max = X_u * U + X_uu * U * U
    Uc = PX210_CRUISE_SPEED_M_S
    T_r_max = (L / 2.0) * 0.5 * rho * Uc**2 * (RUDDER_AREA_REF_M2 * lam**2) * RUDDER_CL_DELTA * RUDDER_MAX_RAD
    kw = dict(
        name="px210" if actuation == "under" else "px210_full",
        mass_kg=m,
        Iz_kg_m2=Iz,
        X_u=X_u,
        X_uu=X_uu,
        Y_v=Y_v,
        Y_vv=Y_vv,
        Z_w=Z_w,
        Z_ww=Y_vv,  # axisymmetric hull
        N_r=N_r,
        N_rr=N_rr,
        T_u_max=T_u_max,
        T_u_reverse_max=REVERSE_THRUST_FRACTION * T_u_max,
        T_v_max=AUX_THRUST_FACTOR * T_u_max if actuation == "full" else 0.0,
        T_w_max=AUX_THRUST_FACTOR * T_u_max,
        T_r_max=T_r_max,
        radius_m=L / 2.0,  # bounding sphere of the hull about the CG (heading-independent)
        length_m=L,
        diameter_m=D,
        cruise_speed_m_s=Uc,
    )
    if added_mass:
        k1, k2, kp = _lamb_k_factors(a, b)
        kw.update(X_udot=k1 * m, Y_vdot=k2 * m, Z_wdot=k2 * m, N_rdot=kp * Iz)
    vehicle = AUV4DOF(**kw)
    return vehicle.with_overrides(**overrides) if overrides else vehicle

