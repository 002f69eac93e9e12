"""The equivalent chain of a rocket's actuator/sensor pair or blend (Table 2, Eq. 36)."""

from __future__ import annotations

import numpy as np

from .._errors import ShapeError, SignConditionError
from .._validation import check_type
from ..model._numeric import NumericRocket
from ._chain import EquivalentChain, equivalent_chain
from ._modal import ModalSystem, modal_form
from ._weights import BlendSpec, blend_spec

__all__ = ["rocket_chain"]


def rocket_chain(rocket: NumericRocket | ModalSystem, input: BlendSpec, output: BlendSpec, *,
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
        (weights normalised to sum 1: a weighted mean of the attitudes).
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
        row is the sensor row of C.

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
    else:
        if modal is not None:
            check_type("modal", modal, ModalSystem)
        modal = rocket
    explicit, w, v = modal.blends(input, output)
    b, c = explicit * (modal.b @ w.vector), np.asarray(v.vector @ modal.c)
    try:
        chain = equivalent_chain(modal.eigenvalues, b, c, method=method, allow_sign_flip=True,
                                 eigenvalue_bound=modal.eigenvalue_bound,
                                 product_bound=modal.blend_bound(w, v), certify=certify)
    except SignConditionError as exc:
        raise SignConditionError(f"pair ({blend_spec(w.weights, explicit)}, {v.label}): "
                                 f"{exc}") from None
    P_phys = np.asarray(np.linalg.solve(modal.modes.T, chain.P.T).T, dtype=float)  # P_modal V^-1
    return EquivalentChain(
        eigenvalues=chain.eigenvalues, masses=chain.masses, springs=chain.springs,
        ground_spring=chain.ground_spring, sign=explicit * chain.sign, d=chain.d, e=chain.e,
        U=chain.U, a=chain.a, P=P_phys, coordinates=modal.coordinates,
        residuals=chain.residuals, input=w.label, output=v.label, modes=modal.modes,
        condition=chain.condition, error_bound=chain.error_bound,
        input_weights=w.weights, output_weights=v.weights)
