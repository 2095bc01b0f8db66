"""Compiled moment kernels (private; the public engine is :mod:`granfabric.moments`).

Every second-order moment the analysis needs is summed in a single pass over
the (N, d) contact arrays.  With numba (a runtime dependency, imported only
when a kernel is first compiled) the pass is one compiled loop whose body is
generated for the dimension, the force data and the frame; without numba,
:mod:`granfabric.moments` walks the contacts in cache-sized chunks with numpy.
Thin (N, d) arrays make numpy's element-wise operations several times slower
than one read of the arrays, which is why the compiled loop exists; the tests
check that both paths agree.

Summation is two-level (blocks of ``BLOCK`` contacts summed separately, then
added), which keeps the round-off of sums over 10^7 contacts near 1e-12
relative.
"""

from __future__ import annotations

import importlib.util
from functools import cache

import numpy as np

__all__ = ["BLOCK", "CHUNK", "COMPILE_MIN", "USE_NUMBA", "compiled_kernel", "outer_sum"]

#: Rows per chunk of the numpy path: a few (CHUNK, 3) float64 arrays stay within a typical L2 cache.
CHUNK = 16384
#: Contacts per block of the compiled two-level summation.
BLOCK = 1024

#: Below this many contacts the numpy path is used (no compilation delay).
COMPILE_MIN = 200_000

#: Whether the compiled path is available (numba importable); tests switch it off to compare the paths.
USE_NUMBA = importlib.util.find_spec("numba") is not None


def column_terms(d: int, has_force: bool) -> list[tuple[str, str]]:
    """Names and generated expressions of the accumulated columns, in layout order.

    The per-contact scalars of the generated loop are ``l{i}`` (branch),
    ``f{i}`` (force vector, ``f_n n`` without force vectors), ``u{i}`` (the
    frame direction), ``fu = f . u``, ``e = |l|``.  The order is the column
    layout of :class:`granfabric.moments.Layout`.
    """
    ax = range(d)
    sym = [(i, j) for i in ax for j in ax if i <= j]
    terms = [("count", "1.0"), ("sum_fn", "fu"), ("sum_ell", "e")]
    terms += [(f"lf{i}{j}", f"l{i} * f{j}") for i in ax for j in ax]
    terms += [(f"lfu{i}{j}", f"l{i} * m{j}") for i in ax for j in ax]
    terms += [(f"uu{i}{j}", f"u{i} * u{j}") for i, j in sym]
    terms += [(f"fuu{i}{j}", f"m{i} * u{j}") for i, j in sym]
    terms += [(f"euu{i}{j}", f"q{i} * u{j}") for i, j in sym]
    if has_force:
        terms += [(f"uf{i}{j}", f"u{i} * f{i}" if i == j else f"0.5 * (u{i} * f{j} + u{j} * f{i})") for i, j in sym]
    return terms


def _contact_lines(d: int, has_force: bool, frame: str, store: bool, indent: str) -> list[str]:
    """Generated statements computing the per-contact scalars of contact ``c``."""
    ax = range(d)
    src = []
    for i in ax:
        src.append(f"l{i} = branch[c, {i}]; n{i} = normal[c, {i}]")
    if has_force:
        src += [f"f{i} = force[c, {i}]" for i in ax]
        src.append("fn = " + " + ".join(f"f{i} * n{i}" for i in ax))
    else:
        src.append("fn = normal_force[c]")
        src += [f"f{i} = fn * n{i}" for i in ax]
    src.append("e = np.sqrt(" + " + ".join(f"l{i} * l{i}" for i in ax) + ")")
    if store:
        src.append("fn_out[c] = fn; ell_out[c] = e")
    if frame == "normal":
        src += [f"u{i} = n{i}" for i in ax]
        src.append("fu = fn")
    else:  # unit branch vector
        src.append("ie = 1.0 / e")
        src += [f"u{i} = l{i} * ie" for i in ax]
        src.append("fu = " + " + ".join(f"f{i} * u{i}" for i in ax))
    src += [f"m{i} = fu * u{i}; q{i} = e * u{i}" for i in ax]
    return [indent + s for s in src]


@cache
def compiled_kernel(d: int, has_force: bool, frame: str, grouped: bool, store: bool):
    """Generate and compile the moment kernel for one case.

    Ungrouped (``grouped=False``): ``kernel(branch, normal, force, normal_force,
    fn_out, ell_out, out)`` adds the column sums into ``out`` (ncol,), with
    scalar accumulators per block of ``BLOCK`` contacts (LLVM keeps them in
    registers: several times faster than small arrays).  Grouped:
    ``kernel(branch, normal, force, normal_force, fn_out, ell_out, groups,
    out)`` adds into ``out`` (K, ncol), through a (K, ncol) block buffer
    flushed every ``max(BLOCK, 8 K)`` contacts (two-level summation at an
    amortised cost of ncol/8 operations per contact).  ``store``: write
    ``f . n`` and ``|l|`` of every contact into ``fn_out`` and ``ell_out``.
    """
    import numba

    terms = column_terms(d, has_force)
    if not grouped:
        src = [
            "def kernel(branch, normal, force, normal_force, fn_out, ell_out, out):",
            "    n = branch.shape[0]",
            f"    for c0 in range(0, n, {BLOCK}):",
            f"        c1 = min(n, c0 + {BLOCK})",
        ]
        src += [f"        s{k} = 0.0" for k in range(len(terms))]
        src.append("        for c in range(c0, c1):")
        src += _contact_lines(d, has_force, frame, store, " " * 12)
        src += [f"            s{k} += {expr}" for k, (_, expr) in enumerate(terms)]
        src += [f"        out[{k}] += s{k}" for k in range(len(terms))]
    else:
        src = [
            "def kernel(branch, normal, force, normal_force, fn_out, ell_out, groups, out):",
            "    n = branch.shape[0]",
            "    K = out.shape[0]",
            f"    step = max({BLOCK}, 8 * K)",
            "    blk = np.zeros_like(out)",
            "    for c0 in range(0, n, step):",
            "        c1 = min(n, c0 + step)",
            "        for c in range(c0, c1):",
            "            g = groups[c]",
        ]
        src += _contact_lines(d, has_force, frame, store, " " * 12)
        src += [f"            blk[g, {k}] += {expr}" for k, (_, expr) in enumerate(terms)]
        src += [
            "        for g in range(K):",
            f"            for k in range({len(terms)}):",
            "                out[g, k] += blk[g, k]",
            "                blk[g, k] = 0.0",
        ]
    namespace = {"np": np}
    name = f"<granfabric moment kernel d={d} force={has_force} frame={frame} grouped={grouped}>"
    exec(compile("\n".join(src), name, "exec"), namespace)  # source generated above from constants, no input
    return numba.njit(nogil=True)(namespace["kernel"])


def outer_sum(a: np.ndarray, b: np.ndarray, weight: np.ndarray | None = None) -> np.ndarray:
    """``sum_c w_c a_c (x) b_c`` for (N, d) arrays, chunked."""
    d1, d2 = a.shape[1], b.shape[1]
    out = np.zeros((d1, d2))
    for s in range(0, a.shape[0], CHUNK):
        ac = a[s : s + CHUNK]
        if weight is not None:
            ac = ac * weight[s : s + CHUNK, None]
        out += ac.T @ b[s : s + CHUNK]
    return out
