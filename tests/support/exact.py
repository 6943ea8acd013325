"""The free damped oscillator m·u'' + c·u' + k·u = 0, u(0) = u0, u'(0) = v0, solved in closed
form with mpmath at any precision: the reference that spreadsheet results are checked against.

Independent of xlbuild on purpose (it imports nothing from it and was written without reading
xlbuild/model.py), so that a mistake there cannot be copied here.  The parameters are taken
exactly: a float as its binary value, a decimal string ("5.1") as that decimal, and every
derived constant (α, q, ω0²) is one exact fraction rounded once.  With

    α = c / 2m,   ω0² = k / m,   q = α² − ω0² = (c² − 4mk) / 4m²,
    C(t) = cosh(√q t),   S(t) = sinh(√q t) / √q      (entire functions of q t²)

the solution is ``u = e^(−αt) [u0 C + (α u0 + v0) S]`` and
``v = e^(−αt) [v0 C − (ω0² u0 + α v0) S]`` in every regime.  C and S use cos/sin of √(−q) t
for q < 0 and are 1 and t for q = 0; mpmath's
sin and sinh keep their relative precision for tiny arguments, so sinh(x)/x near critical damping
cancels nothing.  For q > 0 and √q t > 1, where C and S grow like e^(√q t) and the bracket
cancels down to the decaying answer, the two decaying modes e^(r± t), r± = −α ± √q, are summed
instead (r+ = −ω0² / (α + √q) without cancellation).
"""
from __future__ import annotations

from fractions import Fraction

import mpmath
from mpmath.libmp import from_rational


def exact(x) -> Fraction:
    """A float's exact binary value, or a decimal string's (or int's) exact value."""
    return Fraction(x)


def regime(m, c, k) -> str:
    """The damping regime from the exact sign of c² − 4mk (exact values of the inputs)."""
    d = exact(c) ** 2 - 4 * exact(m) * exact(k)
    return "over-damped" if d > 0 else "critically damped" if d == 0 else "under-damped"


def _mp(x: Fraction):
    """A fraction rounded once, to nearest, at the current precision."""
    return mpmath.mp.make_mpf(from_rational(x.numerator, x.denominator, mpmath.mp.prec, "n"))


def motion_mp(m, c, k, u0, v0, t, dps: int = 50):
    """(u, v) at each time of `t` (floats or decimal strings, taken exactly, or mpf) as mpmath
    numbers of `dps` digits."""
    m, c, k, u0, v0 = map(exact, (m, c, k, u0, v0))
    with mpmath.workdps(dps):
        alpha, w0sq = _mp(c / (2 * m)), _mp(k / m)
        q = _mp((c * c - 4 * m * k) / (4 * m * m))
        u0, v0 = _mp(u0), _mp(v0)
        us, vs = [], []
        for ti in t:
            ti = ti if isinstance(ti, mpmath.mpf) else _mp(exact(ti))  # mpf: for mpmath.diff
            if q > 0 and mpmath.sqrt(q) * ti > 1:
                root = mpmath.sqrt(q)
                fast, slow = -alpha - root, -w0sq / (alpha + root)
                a, b = (v0 - fast * u0) / (2 * root), (v0 - slow * u0) / (2 * root)
                es, ef = mpmath.exp(slow * ti), mpmath.exp(fast * ti)
                us.append(a * es - b * ef)
                vs.append(slow * a * es - fast * b * ef)
                continue
            if q > 0:
                root = mpmath.sqrt(q)
                cq, sq = mpmath.cosh(root * ti), mpmath.sinh(root * ti) / root
            elif q < 0:
                w = mpmath.sqrt(-q)
                cq, sq = mpmath.cos(w * ti), mpmath.sin(w * ti) / w
            else:
                cq, sq = mpmath.mpf(1), ti
            decay = mpmath.exp(-alpha * ti)
            us.append(decay * (u0 * cq + (alpha * u0 + v0) * sq))
            vs.append(decay * (v0 * cq - (w0sq * u0 + alpha * v0) * sq))
        return us, vs


def motion(m, c, k, u0, v0, t, dps: int = 50) -> tuple[list[float], list[float]]:
    """(u, v) at each time of `t`, computed with `dps` digits and rounded to the nearest floats."""
    us, vs = motion_mp(m, c, k, u0, v0, t, dps)
    return [float(x) for x in us], [float(x) for x in vs]
