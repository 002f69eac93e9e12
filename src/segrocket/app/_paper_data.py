"""What the paper prints, as printed, and comparison at printed precision.

Numbers are kept as the paper's text so that their precision is part of the
data: ``"0.0965e6"`` is known to +/- 0.00005e6. Eq. 32/33 are transcribed
once, here (:func:`eq32`). Only the test suite and the ``segrocket paper``
report compare against these; nothing in the library computes with them.
"""

from __future__ import annotations

from decimal import Decimal
from typing import Any

__all__ = ["eq32", "EIGENVALUES", "EQ34_B", "EQ35_C", "TABLE2", "EQ36", "PAIRS", "MISPRINTS",
           "printed_tolerance", "within_printed"]


def eq32(m: Any, I: Any, h: Any, k: Any, T: Any) -> dict[str, Any]:
    """Eq. 32 and Eq. 33 as printed (N = 3, uniform).

    Parameters
    ----------
    m, I, h, k, T : sympy.Symbol or number
        Segment mass, inertia, height, joint stiffness and thrust.

    Returns
    -------
    dict of str to sympy.Matrix
        ``"M"``, ``"K"`` (3, 3), ``"B"`` (3, 4) for inputs ``delta, f1, f2,
        f3``, ``"C"`` (3, 3); coordinates ``theta, phi1, phi2``.

    Raises
    ------
    ImportError
        If SymPy is missing.

    See Also
    --------
    segrocket.derive

    Examples
    --------
    >>> import sympy as sp
    >>> from segrocket import derive
    >>> from segrocket.paper import eq32
    >>> printed = eq32(*sp.symbols("m I h k T", positive=True))
    >>> all((getattr(derive(3), x) - printed[x]).expand().is_zero_matrix for x in "MKBC")
    True
    """
    import sympy as sp
    R = sp.Rational
    return {
        "M": sp.Matrix([[3 * I + 2 * h**2 * m, 2 * I + R(3, 2) * m * h**2, I + h**2 * m / 2],
                        [2 * I + R(3, 2) * m * h**2, 2 * I + R(7, 6) * m * h**2,
                         I + R(5, 12) * m * h**2],
                        [I + h**2 * m / 2, I + R(5, 12) * m * h**2, I + h**2 * m / 6]]),
        "K": sp.Matrix([[0, -R(2, 3) * T * h, -T * h / 6], [0, -R(2, 3) * T * h + k, -T * h / 6],
                        [0, -T * h / 6, -T * h / 6 + k]]),
        "B": sp.Matrix([[R(3, 2) * T * h, h / 2, -h / 2, -R(3, 2) * h],
                        [R(2, 3) * T * h, R(2, 3) * h, -h / 3, -R(4, 3) * h],
                        [T * h / 6, h / 6, h / 6, -R(5, 6) * h]]),
        "C": sp.Matrix([[1, 0, 0], [1, 1, 0], [1, 1, 1]]),
    }

#: The three feasible pairs, as the paper names them (Section 4).
PAIRS = (("delta", "alpha1"), ("-f2", "alpha2"), ("-f3", "alpha3"))

#: Eq. 34, diagonal of Lambda. The third value is a misprint (see MISPRINTS).
EIGENVALUES = ("0", "61.3", "309.0")

#: Eq. 34, b (rows: modes, columns: delta, f1, f2, f3).
EQ34_B = (
    ("2.73", "5.08e-7", "-4.08e-7", "-1.39e-6"),
    ("-14.7", "3.19e-6", "3.19e-6", "-6.38e-6"),
    ("19.9", "-1.05e-5", "1.06e-5", "-8.93e-6"),
)

#: Eq. 35, c (rows: alpha1..alpha3, columns: modes).
EQ35_C = (
    ("1.0", "-0.592", "0.322"),
    ("1.0", "-0.00814", "-0.347"),
    ("1.0", "0.547", "0.322"),
)

#: Table 2: m1, m2, m3, k1, k2 per pair.
TABLE2 = {
    ("delta", "alpha1"): ("0.056", "0.069", "0.242", "7.89", "6.07"),
    ("-f2", "alpha2"): ("0.243e6", "2.11e6", "0.0965e6", "6.71e7", "0.568e7"),
    ("-f3", "alpha3"): ("1.29e5", "1.55e5", "4.38e5", "1.83e7", "1.25e7"),
}

#: Eq. 36: P (physical theta, phi1, phi2 -> chain positions) per pair.
EQ36 = {
    ("delta", "alpha1"): (("1", "0", "0"), ("1", "0.740", "-0.315"), ("1", "0.933", "0.502")),
    ("-f2", "alpha2"): (("1", "1", "0"), ("1", "0.720", "0.298"), ("1", "0.901", "0.406")),
    ("-f3", "alpha3"): (("1", "1", "1"), ("1", "1.302", "0.257"), ("1", "0.489", "0.065")),
}

#: Misprints established by recomputation: with these corrections every value of Table 2
#: and Eq. 36 is reproduced to the printed digits.
MISPRINTS = {
    "Eq. 34 third eigenvalue": "printed 309.0; the model gives 5244/17 = 308.47 (Table 2 agrees)",
    "Eq. 28 first mass": "printed m1 = sqrt(1 / sum b_i c_i); Table 2 needs m1 = 1 / sum b_i c_i",
    "Eq. 26": "should read A^-1 b = A c = x1 / sqrt(m1)",
    "Eq. 28 sign of x_i1": ("x_i1 = sign(c_i) sqrt(b_i c_i / sum b_j c_j); "
                            "positive roots give a wrong P"),
    "Eq. 39 B_w": "first two columns swapped relative to the input order of Eq. 40; D_w missing",
}


def printed_tolerance(text: str) -> float:
    """Half a unit in the last printed digit of ``text`` (e.g. ``"0.0965e6"`` -> 50)."""
    exponent = Decimal(text).as_tuple().exponent
    if not isinstance(exponent, int):
        raise ValueError(f"{text!r} is not a finite printed number")
    return 0.5 * float(Decimal(1).scaleb(exponent))


def within_printed(value: float, text: str) -> bool:
    """Whether ``value`` rounds to the printed ``text`` (within half a unit of its last digit)."""
    return abs(float(value) - float(Decimal(text))) <= printed_tolerance(text) * (1 + 1e-9)
