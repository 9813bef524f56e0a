"""3D Dubins paths for a vehicle with a turning-radius and a pitch limit.

A pose is ``(x_m, y_m, z_m, heading_rad)``; the vehicle is level (pitch 0) at
both ends.  Two models are offered.

``model="vana_owen"`` (default; Vana, Alves Neto, Faigl & Macharet 2020 and
OMPL's ``VanaOwenStateSpace``, Moll 2024)
    The *3D* curvature is bounded by ``1 / rho`` and the pitch (flight-path
    angle) is continuous with ``|pitch| <= pitch_max``.  The path is
    decoupled: its horizontal projection has radius ``R >= rho`` (a prefix
    arc -- helix loops and/or a pre-turn -- then a planar Dubins word) and its
    height profile ``z(s)`` over horizontal arc length ``s`` is a planar
    Dubins path of radius ``Rv`` with ``1/R**2 + 1/Rv**2 = 1/rho**2``:
    pitch-up arc, straight climb, pitch-down arc.  That bounds the 3D
    curvature, ``kappa**2 = kappa_h**2 cos(gamma)**4 + kappa_v**2 <= 1/rho**2``.
    ``R`` is chosen by a global search (log grid over ``R``, every word, loop
    counts and pre-turns, then root finding / golden section), so the result
    is never longer than OMPL's local search on the same model and often
    much shorter.

``model="airplane"`` (Chitsaz & LaValle 2007; Owen, Beard & McLain 2014)
    Classical Dubins airplane: the *horizontal* turning radius is ``>= rho``
    and ``|pitch| <= pitch_max`` but pitch may jump.  The optimum flies a
    horizontal curve of length ``L`` at constant climb angle
    ``atan(|dz| / L)``: the 2D Dubins path when that is steep enough,
    otherwise a curve lengthened (intermediate turn, helix loops, larger
    radius) to exactly ``L = |dz| / tan(pitch_max)``, length
    ``|dz| / sin(pitch_max)``.  It relaxes ``vana_owen``, so its length is a
    lower bound for it.

The altitude *case* follows Owen et al.: with ``L_h`` the 2D Dubins length at
radius ``rho``, ``low`` when ``|dz| <= L_h tan(pitch_max)``, ``high`` when
``|dz| > (L_h + 2 pi rho) tan(pitch_max)``, else ``medium``.

The search is compiled with numba (``cache=True``); the first call in a fresh
environment pays a few seconds of compilation.  See ``docs/dubins.md``.

The package: :mod:`.model` (the path object and its vertical profile),
:mod:`.kernels` (the compiled radius search), :mod:`.search` (the solvers and
:func:`dubins3d_shortest`), :mod:`.measure` (curvature and pitch of samples).
"""

from .measure import max_curvature_3d, max_curvature_and_pitch, menger_curvature
from .model import MODELS, Dubins3DPath
from .search import altitude_case, dubins3d_shortest

__all__ = [
    "MODELS",
    "Dubins3DPath",
    "altitude_case",
    "dubins3d_shortest",
    "max_curvature_3d",
    "max_curvature_and_pitch",
    "menger_curvature",
]
