"""Matrices whose entries are polynomials in state variables with parameter-dependent
coefficients: the form of the nonlinear rocket's symbolic derivation.

The nonlinear rocket's Kane's equations are exact polynomials in ``cos(alpha_j)``,
``sin(alpha_j)``, the speeds, ``cos(delta)``, ``sin(delta)`` and the thruster forces, with
coefficients that are rational functions of the parameters (see
:mod:`segrocket.symbolic._nonlinear`). Stored as

* ``variables``: the names of the state variables ``z``;
* ``monomials``: exponent rows, one per monomial ``prod_v z_v ** e_v``;
* per matrix: its shape and a sparse list of ``(entry, monomial, coefficient tree)``, the
  coefficient being an expression tree over the parameter names
  (:mod:`segrocket.model._compiled`).

It is the symbolic side only (:attr:`segrocket.NonlinearRocket.polynomials`, from which
:attr:`~segrocket.NonlinearRocket.mass_matrix` and ``forcing`` are built); the numeric
model is evaluated by the multibody engine, never from these polynomials.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from ._compiled import Tree

__all__ = ["PolynomialMatrices", "Block"]

#: One matrix: ``(shape, [(flat entry index, monomial index, coefficient tree), ...])``.
Block = tuple[tuple[int, int], list[tuple[int, int, Tree]]]


class PolynomialMatrices:
    """Several matrices polynomial in ``variables`` with coefficients over ``parameters``.

    Parameters
    ----------
    parameters : sequence of str
        Names of the parameters (the coefficients' symbols), in call order.
    variables : sequence of str
        Names of the state variables ``z``.
    monomials : sequence of sequence of int
        Exponent rows, each of length ``len(variables)``.
    blocks : mapping of str to Block
        The matrices (see the module docstring).
    """

    parameters: tuple[str, ...]
    variables: tuple[str, ...]
    monomials: npt.NDArray[np.int64]
    blocks: dict[str, Block]

    def __init__(self, parameters: Sequence[str], variables: Sequence[str],
                 monomials: Sequence[Sequence[int]], blocks: Mapping[str, Block]) -> None:
        self.parameters = tuple(parameters)
        self.variables = tuple(variables)
        self.monomials = np.asarray(monomials, dtype=np.int64).reshape(-1, len(self.variables))
        self.blocks = {name: ((int(shape[0]), int(shape[1])), list(terms))
                       for name, (shape, terms) in blocks.items()}
