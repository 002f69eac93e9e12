"""The equivalent chain of a rocket's actuator/sensor pair or blend (Table 2, Eq. 36)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .._errors import ParameterError, ShapeError, SignConditionError
from .._validation import check_type, integer, positive_number
from ..model._numeric import NumericRocket
from ..model._stations import stations_of
from ._chain import EquivalentChain, equivalent_chain
from ._modal import ModalSystem, modal_form
from ._weights import BlendSpec, blend_spec

__all__ = ["rocket_chain", "kept_modes"]


def rocket_chain(rocket: NumericRocket | ModalSystem, input: BlendSpec, output: BlendSpec, *,
                 modes: int | None = None, max_frequency: float | None = None,
                 method: str = "rkpw", modal: ModalSystem | None = None,
                 certify: bool = False) -> EquivalentChain:
    """Equivalent chain of one actuator/sensor pair of a rocket model (Table 2, Eq. 36).

    Parameters
    ----------
    rocket : NumericRocket or ModalSystem
        The model (``modal_form`` is applied to a NumericRocket).
    input : str or mapping of str to float
        ``"delta"``, ``"f1"``, ...; a leading ``-`` (``"-f2"``) negates it.
        An input that needs the sign flip of Eq. 31 gets it automatically
        (``chain.sign == -1``). A blend ``{"delta": 1.0, "f3": -0.2}`` (or
        the text ``"delta=1,f3=-0.2"``) drives several inputs with fixed
        weights, normalised so that the largest is +1.
    output : str or mapping of str to float
        ``"alpha1"``, ..., or a blend ``{"alpha1": 0.5, "alpha3": 0.5}``
        (weights normalised to sum 1: a weighted mean of the attitudes). On a
        segmented rocket a signal may be named by its station, ``"alpha@4.5"``
        (the attitude of the segment that holds 4.5 m from the base; see
        :mod:`segrocket.model._stations`).
    modes : int, optional
        Build the chain on a reduced model: the rigid mode(s) and the first
        ``modes`` elastic modes (at least 1) only; by default every mode.
        The sign condition is then checked on those modes only.
    max_frequency : float, optional
        Instead of ``modes``: keep the modes with ``omega_i = sqrt(lambda_i) <=
        max_frequency`` [rad/s] (at least one elastic mode).
    method : {"rkpw", "lanczos", "dense"}, default "rkpw"
        Inverse-eigenvalue solver (see :func:`jacobi_from_spectrum`).
    modal : ModalSystem, optional
        Reuse an existing modal form of ``rocket`` (a NumericRocket).
    certify : bool, default False
        The full certificate of the chain instead of the default check (see
        :func:`equivalent_chain`).

    Returns
    -------
    EquivalentChain
        ``P`` maps the rocket's physical coordinates (``theta, phi1, ...``)
        to chain positions: ``P = M^-1/2 U A^-1 V^-1`` (Eq. 36); its first
        row is the sensor row of C. On a reduced model (``modes`` or
        ``max_frequency``) the chain has one mass per kept mode and ``P`` maps
        to the positions of the kept modes' motion (the rows of ``V^-1`` of
        those modes); its first row is then the sensor's reading of the kept
        modes only.

    Raises
    ------
    NameLookupError
        Unknown input or output name.
    DataError
        A malformed blend: repeated names, non-finite or all-zero weights,
        output weights summing to zero.
    SignConditionError
        The pair fails Eq. 30/31 (the message names the modes).
    ArgumentTypeError, ShapeError
        ``rocket`` or ``modal`` of the wrong kind, or a ``modal`` of another
        size than ``rocket``.
    ParameterError
        ``modes`` not an integer from 1 to the number of elastic modes,
        ``max_frequency`` not a positive number or below the first elastic
        mode, or both given.

    See Also
    --------
    equivalent_chain, screen, simulate

    References
    ----------
    Table 2 and Eq. 36 of the paper.

    Examples
    --------
    >>> from segrocket import derive, rocket_chain
    >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
    >>> [round(float(m), 5) for m in chain.masses]  # Table 2, first row
    [0.05607, 0.06851, 0.24228]
    >>> blend = rocket_chain(derive(3).numeric(), {"f2": -2.0, "f3": -0.5}, "alpha2")
    >>> blend.input, blend.sign, blend.signed_input
    ('f2=1,f3=0.25', -1, 'f2=-1,f3=-0.25')

    A reduced model (the rigid mode and the first elastic mode), sensed at a station:

    >>> small = rocket_chain(derive(3).numeric(), "delta", "alpha@5", modes=1)
    >>> small.n, small.P.shape, small.output, small.stations["alpha1"]
    (2, (2, 3), 'alpha1', 5.0)
    """
    check_type("rocket", rocket, (NumericRocket, ModalSystem))
    if isinstance(rocket, NumericRocket):
        if modal is None:
            modal = modal_form(rocket)
        else:
            check_type("modal", modal, ModalSystem, " (see modal_form)")
            if modal.n_modes != rocket.n_segments or modal.inputs != rocket.inputs \
                    or modal.outputs != rocket.outputs:
                raise ShapeError(f"modal is the modal form of another model ({modal.n_modes} "
                                 f"modes, inputs {list(modal.inputs)}) than the "
                                 f"{rocket.n_segments}-segment rocket")
            if modal.stations is None:  # the rocket's stations, for names such as alpha@4.5
                modal = replace(modal, stations=stations_of(rocket.description))
    else:
        if modal is not None:
            check_type("modal", modal, ModalSystem)
        modal = rocket
    keep = kept_modes(modal, modes, max_frequency)
    explicit, w, v = modal.blends(input, output)
    assert modal.eigenvalue_bound is not None  # filled in by ModalSystem
    b, c = explicit * (modal.b @ w.vector), np.asarray(v.vector @ modal.c)
    try:
        chain = equivalent_chain(modal.eigenvalues[keep], b[keep], c[keep], method=method,
                                 allow_sign_flip=True,
                                 eigenvalue_bound=modal.eigenvalue_bound[keep],
                                 product_bound=modal.blend_bound(w, v)[keep], certify=certify)
    except SignConditionError as exc:
        raise SignConditionError(f"pair ({blend_spec(w.weights, explicit)}, {v.label}): "
                                 f"{exc}") from None
    # P_modal times the kept rows of V^-1; P_modal V^-1 by one solve when every mode is kept
    if keep.size == modal.n_modes:
        P_phys = np.asarray(np.linalg.solve(modal.modes.T, chain.P.T).T, dtype=float)
    else:
        rows = np.linalg.solve(modal.modes.T, np.eye(modal.n_modes)[:, keep]).T
        P_phys = np.asarray(chain.P @ rows, dtype=float)
    stations = {**w.stations, **v.stations}
    length = modal.stations.length if modal.stations is not None else float("nan")
    return EquivalentChain(
        eigenvalues=chain.eigenvalues, masses=chain.masses, springs=chain.springs,
        ground_spring=chain.ground_spring, sign=explicit * chain.sign, d=chain.d, e=chain.e,
        U=chain.U, a=chain.a, P=P_phys, coordinates=modal.coordinates,
        residuals=chain.residuals, input=w.label, output=v.label,
        modes=modal.modes[:, keep],
        condition=chain.condition, error_bound=chain.error_bound,
        input_weights=w.weights, output_weights=v.weights, stations=stations, length=length)


def kept_modes(modal: ModalSystem, modes: int | None, max_frequency: float | None
               ) -> np.ndarray:
    """Indices of the modes a reduced model keeps: every rigid mode and the first ``modes``
    elastic ones, or those with ``sqrt(lambda) <= max_frequency`` (all by default).

    Rigid modes are the eigenvalues within their error bound of 0 (as the chain decides).

    Raises
    ------
    ParameterError
        ``modes`` not an integer from 1 to the number of elastic modes, ``max_frequency``
        not a positive number or below the first elastic mode, or both given.
    """
    lam = np.asarray(modal.eigenvalues)
    n = lam.size
    if modes is None and max_frequency is None:
        return np.arange(n)
    if modes is not None and max_frequency is not None:
        raise ParameterError("give modes or max_frequency, not both")
    rigid = np.abs(lam) <= np.asarray(modal.eigenvalue_bound)
    elastic = np.flatnonzero(~rigid)
    if elastic.size == 0:
        raise ParameterError("the model has no elastic mode to keep")
    if modes is not None:
        count = integer("modes", modes, low=1, high=int(elastic.size), error=ParameterError,
                        rule=f"the elastic modes kept; the model has {elastic.size}")
        kept = elastic[:count]
    else:
        limit = positive_number("max_frequency", max_frequency, error=ParameterError,
                                unit="rad/s")
        omega = np.sqrt(lam[elastic])
        kept = elastic[omega <= limit]
        if kept.size == 0:
            raise ParameterError(f"max_frequency = {limit:g} rad/s is below the first elastic "
                                 f"mode ({omega[0]:.6g} rad/s): keep at least one")
    return np.sort(np.concatenate([np.flatnonzero(rigid), kept]))
