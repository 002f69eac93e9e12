"""Sign screening of actuator/sensor pairs (paper Eq. 30, 31)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import numpy.typing as npt

from .._display import html_table, text_table
from .._errors import ArgumentTypeError, NameLookupError
from .._validation import FrozenDict, check_products, check_type, freeze, positive_number
from ._modal import ModalSystem
from ._weights import BlendSpec, blend_spec

__all__ = ["PairScreen", "Screening", "screen", "sign_condition", "feasible_count",
           "ZERO_RTOL"]

#: A fixed relative threshold for "zero" products, for the ``zero_rtol`` override:
#: ``screen(modal, zero_rtol=ZERO_RTOL)`` judges products by it instead of their bounds.
ZERO_RTOL = 1e-12


@dataclass(frozen=True)
class PairScreen:
    """The verdict on one (input, output) pair.

    Attributes
    ----------
    input, output : str
    feasible : bool
        Whether Eq. 30 (all ``b_i c_i > 0``, ``sign = +1``) or Eq. 31 (all
        ``< 0``, ``sign = -1``: use the input ``-u``) holds.
    sign : int
        +1, -1, or 0 when infeasible.
    products : tuple of float
        ``b_i c_i`` per mode.
    reason : str
        Why the pair fails ("" when feasible).
    input_weights : mapping of str to float
        The normalised input blend (``{"f2": 1.0}`` for a single input).
    zero_modes, positive_modes, negative_modes : tuple of int
        1-based mode numbers by sign of ``b_i c_i``.

    Examples
    --------
    >>> from segrocket import derive, modal_form, screen
    >>> verdict = screen(modal_form(derive(3).numeric())).get("delta", "alpha2")
    >>> verdict.feasible, verdict.positive_modes, verdict.negative_modes
    (False, (1, 2), (3,))
    """

    input: str
    output: str
    feasible: bool
    sign: int
    products: tuple[float, ...]
    reason: str
    zero_modes: tuple[int, ...]
    positive_modes: tuple[int, ...]
    negative_modes: tuple[int, ...]
    input_weights: Mapping[str, float] = field(default_factory=FrozenDict)

    def __post_init__(self) -> None:
        freeze(self, mappings=("input_weights",))

    def _repr_html_(self) -> str:
        verdict = (f"feasible with sign {self.sign:+d} (Eq. {30 if self.sign > 0 else 31})"
                   if self.feasible else f"infeasible: {self.reason}")
        rows: list[list[object]] = [["mode", "b_i c_i"]]
        rows += [[i + 1, f"{v:.4g}"] for i, v in enumerate(self.products[:40])]
        return html_table(rows, f"PairScreen ({self.input}, {self.output}): {verdict}")

    @property
    def signed_input(self) -> str:
        """``"-f2"`` for a pair that needs the input sign flipped, else the input name (for
        a blend its weights times the sign, ``"f2=-1,f3=-0.25"``)."""
        if not self.input_weights:
            return f"-{self.input}" if self.sign < 0 else self.input
        return blend_spec(self.input_weights, -1 if self.sign < 0 else 1)


def sign_condition(products: npt.ArrayLike, bound: npt.ArrayLike = 0.0, *,
                   source: str = "given"
                   ) -> tuple[int, str, tuple[int, ...], tuple[int, ...], tuple[int, ...]]:
    """Classify products ``b_i c_i``: returns ``(sign, reason, zero, positive, negative)``.

    A product is zero when ``|b_i c_i| <= bound_i`` (absolute, scalar or per
    mode; 0 means "exactly 0"). Mode numbers are 1-based. ``sign`` is +1
    (Eq. 30), -1 (Eq. 31) or 0. ``source`` names the origin of the bound in
    the message.
    """
    p = np.asarray(products, dtype=float)
    tol = np.broadcast_to(np.asarray(bound, dtype=float), p.shape)
    zero = np.abs(p) <= tol
    pos = tuple(int(i) + 1 for i in np.flatnonzero((p > 0) & ~zero))
    neg = tuple(int(i) + 1 for i in np.flatnonzero((p < 0) & ~zero))
    zer = tuple(int(i) + 1 for i in np.flatnonzero(zero))
    if zer and not np.any(p):
        return 0, ("b_i c_i = 0 exactly for every mode: the input has no effect on this output "
                   "(e.g. the gimbal delta at T = 0, a coasting rocket)"), zer, pos, neg
    if zer:
        exact = [i for i in zer if p[i - 1] == 0]
        near = [i for i in zer if p[i - 1] != 0]
        parts = []
        if exact:
            parts.append(f"b_i c_i = 0 exactly for mode(s) {_list(tuple(exact))}")
        if near:
            parts.append("; ".join(f"b_i c_i = {p[i - 1]:.2g} for mode {i}, within the "
                                   f"{tol[i - 1]:.2g} accuracy bound of the {source} data"
                                   for i in near))
        return 0, (f"{'; '.join(parts)}: uncontrollable or unobservable from this pair (as "
                   f"far as the data can tell), so no chain with actuator and sensor on mass "
                   f"1"), zer, pos, neg
    if not neg:
        return 1, "", zer, pos, neg
    if not pos:
        return -1, "", zer, pos, neg
    reason = (f"sign of b_i c_i differs between modes: positive for mode(s) {_list(pos)}, "
              f"negative for mode(s) {_list(neg)} (Eq. 30/31 need one sign for all)")
    return 0, reason, zer, pos, neg


def _no_effect(name: str) -> str:
    """Why a pair whose input column of b is exactly zero fails (e.g. the gimbal at T = 0)."""
    why = " at T = 0 (a coasting rocket: the gimbal turns no thrust)" if name == "delta" else ""
    return (f"{name} has no effect{why}: its column of b is zero, so no mode is controllable "
            f"from it")


def _list(modes: tuple[int, ...]) -> str:
    return ", ".join(map(str, modes))


class Screening(tuple[PairScreen, ...]):
    """Tuple of :class:`PairScreen`, one per (input, output), with a readable table.

    Examples
    --------
    >>> from segrocket import derive, modal_form, screen
    >>> pairs = screen(modal_form(derive(3).numeric()))
    >>> len(pairs), pairs.get("f2", "alpha2").sign
    (12, -1)
    """

    @property
    def feasible(self) -> tuple[PairScreen, ...]:
        """The pairs that satisfy Eq. 30 or Eq. 31."""
        return tuple(p for p in self if p.feasible)

    def get(self, input: str, output: str) -> PairScreen:
        """The verdict on one pair.

        Parameters
        ----------
        input : str
            The input, named without sign (``"f2"``).
        output : str

        Returns
        -------
        PairScreen

        Raises
        ------
        NameLookupError
            If the pair was not screened.
        """
        for p in self:
            if p.input == input and p.output == output:
                return p
        raise NameLookupError(f"no screened pair ({input!r}, {output!r}); the pairs are "
                              f"{', '.join(f'({p.input}, {p.output})' for p in self)}")

    def _rows(self, limit: int | None = None) -> list[list[str]]:
        """The table; with ``limit``, beyond that many pairs only the feasible ones."""
        rows = [["input", "output", "feasible", "sign", "signs of b_i c_i", "reason"]]
        shown = self if limit is None or len(self) <= limit else self.feasible
        for p in shown:
            signs = "".join("0" if i + 1 in p.zero_modes else ("+" if v > 0 else "-")
                            for i, v in enumerate(p.products))
            rows.append([p.input, p.output, "yes" if p.feasible else "no",
                         {1: "+1", -1: "-1", 0: ""}[p.sign], signs,
                         "" if p.feasible else p.reason.split(":")[0].split(" (")[0]])
        return rows

    def table(self) -> str:
        """Aligned text table: input, output, feasible, sign, signs of b_i c_i, reason."""
        return text_table(self._rows())

    def __repr__(self) -> str:
        head = f"Screening({len(self)} pairs, {len(self.feasible)} feasible)"
        if len(self) > _SHOWN:
            return f"{head}; the feasible pairs (.table() lists all):\n" + text_table(
                self._rows(_SHOWN))
        return f"{head}\n{self.table()}"

    def _repr_html_(self) -> str:
        more = "; the feasible ones shown (.table() lists all)" if len(self) > _SHOWN else ""
        return html_table(self._rows(_SHOWN), f"Screening: {len(self)} pairs, "
                                              f"{len(self.feasible)} feasible (Eq. 30/31){more}")


#: Screenings with more pairs show only their feasible pairs in reprs and HTML.
_SHOWN = 30


def screen(modal: ModalSystem, *, zero_rtol: float | None = None,
           pairs: Sequence[tuple[BlendSpec, BlendSpec]] | None = None) -> Screening:
    r"""Check every (input, output) pair of a modal system against Eq. 30/31.

    Parameters
    ----------
    modal : ModalSystem
    zero_rtol : float, optional
        By default a product ``b_i c_i`` is zero when it is within its
        accuracy bound (:meth:`ModalSystem.product_bound`: what the
        computation that produced ``b`` and ``c`` can resolve; 0, i.e.
        "exactly zero", for a ModalSystem built from exact data). A number
        overrides that with the fixed relative rule ``|b_i c_i| <= zero_rtol
        * max_j |b_j c_j|`` (e.g. ``ZERO_RTOL = 1e-12``).
    pairs : sequence of (input, output), optional
        Screen these pairs only; each input and output may be a name or a
        blend (``({"delta": 1.0, "f3": -0.2}, "alpha1")``, see
        :func:`rocket_chain`). A blend's verdict is listed under its
        normalised label (``"delta=1,f3=-0.2"``), its products are ``(b w)_i
        (v c)_i`` and their bounds are carried through the weights
        (:meth:`ModalSystem.blend_bound`). Default: every single pair.

    Returns
    -------
    Screening
        One :class:`PairScreen` per pair, inputs outer, outputs inner (or in
        the order of ``pairs``).

    Raises
    ------
    ArgumentTypeError
        If ``modal`` is not a :class:`ModalSystem`, or ``pairs`` is not a
        sequence of (input, output) pairs.
    NameLookupError, DataError
        Unknown names or malformed blends in ``pairs``.
    DataError
        If ``zero_rtol`` is negative or not finite, or a product ``b_i c_i``
        overflows or underflows the double range.

    See Also
    --------
    modal_form, rocket_chain, feasible_blend

    Notes
    -----
    A pair with modal products :math:`p_i = b_i c_i` (input :math:`u`, output
    :math:`y`, mode :math:`i`) has an equivalent chain with the actuator and the
    sensor on its first mass only if every mode is controllable and observable
    from it and all products have one sign:

    .. math::

        b_i c_i > 0 \;\; \forall i \quad \text{(Eq. 30)} \qquad \text{or}
        \qquad b_i c_i < 0 \;\; \forall i \quad \text{(Eq. 31, input negated)},

    where "zero" means within the accuracy bound of the product
    (:meth:`ModalSystem.product_bound`) unless ``zero_rtol`` is given.

    References
    ----------
    Eqs. 30 and 31 of the paper.

    Examples
    --------
    >>> from segrocket import derive, modal_form, screen
    >>> modal = modal_form(derive(3).numeric())
    >>> [p.signed_input + "," + p.output for p in screen(modal).feasible]
    ['delta,alpha1', '-f2,alpha2', '-f3,alpha3']
    >>> blend = screen(modal, pairs=[({"f2": 1.0, "f3": 0.25}, "alpha2")])[0]
    >>> blend.input, blend.feasible, blend.signed_input
    ('f2=1,f3=0.25', True, 'f2=-1,f3=-0.25')
    """
    check_type("modal", modal, ModalSystem, " (see modal_form)")
    rel = None if zero_rtol is None else positive_number("zero_rtol", zero_rtol,
                                                         allow_zero=True)
    rows: list[tuple[str, str, npt.NDArray[np.float64], npt.NDArray[np.float64],
                     Callable[[], npt.NDArray[np.float64]], Mapping[str, float]]] = []
    if pairs is None:  # every single pair: columns of b and rows of c, checked in one call
        _products, bounds = _single_pairs(modal)
        for j, u in enumerate(modal.inputs):
            for i, y in enumerate(modal.outputs):
                rows.append((u, y, modal.b[:, j], modal.c[i, :],
                             partial(bounds.__getitem__, (j, i)), FrozenDict({u: 1.0})))
    else:
        if isinstance(pairs, (str, bytes, Mapping)) or not isinstance(pairs, Sequence) or \
                not all(isinstance(p, (tuple, list)) and len(p) == 2 for p in pairs):
            raise ArgumentTypeError(f"pairs must be a sequence of (input, output) pairs, got "
                                    f"{pairs!r}")
        for spec_u, spec_y in pairs:
            _, w, v = modal.blends(spec_u, spec_y)
            b, c = modal.b @ w.vector, v.vector @ modal.c
            check_products(b[None, :], c[None, :], where=lambda i, w=w, v=v: (
                f"pair ({w.label}, {v.label}), mode {i[1] + 1}"))
            rows.append((w.label, v.label, b, c, partial(modal.blend_bound, w, v),
                         w.weights))
    out = []
    for u, y, b, c, product_bound, weights in rows:
        products = b * c
        if rel is None:
            bound, source = product_bound(), "modal-form"
        else:
            bound, source = rel * np.abs(products).max(), f"zero_rtol = {rel:g} relative"
        sign, reason, zer, pos, neg = sign_condition(products, bound, source=source)
        if not np.any(b):
            reason = _no_effect(u)
        out.append(PairScreen(u, y, sign != 0, sign, tuple(products.tolist()), reason, zer,
                              pos, neg, weights))
    return Screening(out)


def _single_pairs(modal: ModalSystem) -> tuple[npt.NDArray[np.float64],
                                                npt.NDArray[np.float64]]:
    """The products ``b_i c_i`` of every single pair and their bounds
    (:meth:`ModalSystem.product_bound`), both of shape (inputs, outputs, modes), checked
    for overflow and underflow."""
    b, c = modal.b.T[:, None, :], modal.c[None, :, :]
    check_products(b, c, where=lambda i: (
        f"pair ({modal.inputs[i[0]]}, {modal.outputs[i[1]]}), mode {i[2] + 1}"))
    bb = np.asarray(modal.b_bound).T[:, None, :]
    cb = np.asarray(modal.c_bound)[None, :, :]
    return b * c, np.abs(b) * cb + bb * np.abs(c) + bb * cb


def feasible_count(modal: ModalSystem) -> int:
    """The number of feasible single pairs of ``modal``: ``len(screen(modal).feasible)``
    without the verdicts' texts (every pair's sign condition at once).

    Parameters
    ----------
    modal : ModalSystem

    Returns
    -------
    int
        The pairs whose products ``b_i c_i`` are all beyond their accuracy bounds
        (:meth:`ModalSystem.product_bound`) and of one sign.

    Raises
    ------
    ArgumentTypeError
        If ``modal`` is not a :class:`ModalSystem`.
    DataError
        If a product ``b_i c_i`` overflows or underflows the double range.

    See Also
    --------
    screen, sign_condition

    References
    ----------
    Eqs. 30 and 31 of the paper.

    Examples
    --------
    >>> from segrocket import derive, modal_form
    >>> from segrocket.core._screening import feasible_count
    >>> feasible_count(modal_form(derive(3).numeric()))
    3
    """
    check_type("modal", modal, ModalSystem, " (see modal_form)")
    products, bounds = _single_pairs(modal)
    beyond = (np.abs(products) > bounds).all(axis=2)
    one_sign = (products > 0).all(axis=2) | (products < 0).all(axis=2)
    return int(np.count_nonzero(beyond & one_sign))
