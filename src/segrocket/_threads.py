"""A local limit on BLAS threads around dense kernels of moderate size (private, base layer).

The eigenvalue and Schur routines that :func:`segrocket.critical_thrust` and
:func:`segrocket.stability_map` call many times are dominated by the
Hessenberg reduction, which OpenBLAS threads poorly at the sizes of these
models (a few hundred): on a 2-core machine ``scipy.linalg.eigvals`` of a
500 x 500 matrix takes 0.17 s with two threads and 0.08 s with one. With
`threadpoolctl <https://github.com/joblib/threadpoolctl>`_ installed
(``pip install 'segrocket[fast]'``; it is in the ``dev`` extra), such
kernels run under :func:`blas_threads`, which limits the BLAS libraries
loaded in the process to one thread for the duration of the call and
restores the previous setting on exit; without it the call runs with the
process's setting, unchanged. Nothing is changed at import or left changed
after a call. The limit is process-wide while it lasts (threadpoolctl sets
the libraries' own thread counts), as with scikit-learn's use of it.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["blas_threads", "THREADED_SIZE"]

#: Matrices from this order on are worth the limit (below it OpenBLAS runs one thread
#: anyway and the limit's 30 microseconds would be the cost).
THREADED_SIZE = 64

_controller: Any = None


def _get_controller() -> Any:
    """threadpoolctl's controller of the BLAS libraries loaded now (made once), or None."""
    global _controller
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:
            _controller = False
        else:
            # the controller sees the libraries loaded when it is made: SciPy's own BLAS
            # (not NumPy's in SciPy's wheels) must be among them
            import scipy.linalg  # noqa: F401
            _controller = ThreadpoolController()
    return _controller or None


@contextmanager
def blas_threads(size: int, limit: int = 1) -> Iterator[None]:
    """Run the block with at most ``limit`` BLAS threads when the matrices are of order
    ``size >= THREADED_SIZE`` and threadpoolctl is installed; restore the setting on exit."""
    controller = _get_controller() if size >= THREADED_SIZE else None
    if controller is None:
        yield
        return
    with controller.limit(limits=limit, user_api="blas"):
        yield
