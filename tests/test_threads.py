"""The local BLAS thread limit: engaged inside the dense kernels, nothing changed after."""

import pytest

from segrocket import _threads, beam_parameters, critical_thrust

threadpoolctl = pytest.importorskip("threadpoolctl")


def blas_counts() -> list[int]:
    return [lib["num_threads"] for lib in threadpoolctl.threadpool_info()
            if lib["user_api"] == "blas"]


def test_limit_inside_and_restored_after() -> None:
    before = blas_counts()
    with _threads.blas_threads(_threads.THREADED_SIZE):
        inside = blas_counts()
    assert inside and all(n == 1 for n in inside)
    assert blas_counts() == before


def test_small_kernels_run_with_the_setting_unchanged() -> None:
    before = blas_counts()
    with _threads.blas_threads(_threads.THREADED_SIZE - 1):
        assert blas_counts() == before


def test_limit_restored_when_the_block_raises() -> None:
    before = blas_counts()
    with pytest.raises(RuntimeError, match="inside"), _threads.blas_threads(500):
        raise RuntimeError("inside the limited block")
    assert blas_counts() == before


def test_critical_thrust_leaves_the_thread_setting_as_it_was() -> None:
    before = blas_counts()
    params = dict(beam_parameters(70, length=30.0, mass=1.5e5, EI=6e8, thrust=0.0))
    assert critical_thrust(70, params).kind == "flutter"
    assert blas_counts() == before


def test_no_threadpoolctl_means_no_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_threads, "_controller", False)
    before = blas_counts()
    with _threads.blas_threads(500):
        assert blas_counts() == before


@pytest.mark.subprocess
def test_the_limit_reaches_scipys_own_blas_when_it_is_the_first_use() -> None:
    """SciPy's wheels bundle their own OpenBLAS, loaded with ``scipy.linalg``; threadpoolctl
    sees only the libraries loaded when its controller is made. Made first, before any
    SciPy call of the process, the controller still limits SciPy's library."""
    import subprocess
    import sys
    code = (
        "import threadpoolctl\n"
        "from segrocket import _threads\n"
        "with _threads.blas_threads(_threads.THREADED_SIZE):\n"
        "    libs = [(l['filepath'], l['num_threads']) for l in threadpoolctl.threadpool_info()"
        " if l['user_api'] == 'blas']\n"
        "assert any('scipy' in path for path, _ in libs), libs\n"
        "assert all(n == 1 for _, n in libs), libs\n")
    subprocess.run([sys.executable, "-c", code], check=True)
