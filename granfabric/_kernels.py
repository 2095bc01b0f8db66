"""Fused reductions over contacts (private).

Every second-order moment the analysis needs is summed in a single pass over
the (N, d) arrays.  With numba (a runtime dependency) the pass is one
compiled loop; without it, a numpy fallback walks the contacts in
cache-sized chunks.  Thin (N, d) arrays make numpy's element-wise operations
and ``a.T @ b`` several times slower than one read of the arrays, which is
why the compiled loop exists; the tests check that both paths agree.

Summation is two-level (blocks of ``BLOCK`` contacts summed separately,
then added), which keeps the round-off of sums over 10^7 contacts near
1e-12 relative.
"""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np

#: Rows per chunk: three (CHUNK, 3) float64 arrays stay within a typical L2 cache.
CHUNK = 16384
#: Contacts per block of the compiled two-level summation.
BLOCK = 1024

#: Below this many contacts the numpy path is used (no compilation delay).
COMPILE_MIN = 200_000

try:  # numba is a runtime dependency; the fallback keeps the core importable without it
    import numba as _nb
except ImportError:  # pragma: no cover - exercised by forcing USE_NUMBA = False in tests
    _nb = None

USE_NUMBA = _nb is not None

# Layout of the flat accumulator of the compiled kernel.
_FULL = ("lf", "nf", "lfn")  # d*d entries each (lf, nf only with force vectors)
_SYM = ("nn", "fnn", "enn")  # d(d+1)/2 entries each


def _names(d: int, has_force: bool) -> list[str]:
    full = [(i, j) for i in range(d) for j in range(d)]
    sym = [(i, j) for i in range(d) for j in range(d) if i <= j]
    kinds = _FULL if has_force else ("lfn",)
    return (
        [f"{k}{i}{j}" for k in kinds for i, j in full] + [f"{k}{i}{j}" for k in _SYM for i, j in sym] + ["sfn", "sel"]
    )


@cache
def _compiled_kernel(d: int, has_force: bool):
    """Generate and compile a moment kernel for dimension ``d``.

    The loop body is written out with scalar accumulators (generated
    source), which lets LLVM keep them in registers: several times faster
    than accumulating into small arrays.  Blocks of BLOCK contacts are summed
    separately, then added (two-level summation).
    """
    ax = range(d)
    names = _names(d, has_force)
    src = [
        "def kernel(branch, normal, force, normal_force, fn_out, ell_out, out):",
        "    n = branch.shape[0]",
        f"    for c0 in range(0, n, {BLOCK}):",
        f"        c1 = min(n, c0 + {BLOCK})",
    ]
    src += [f"        {nm} = 0.0" for nm in names]
    src.append("        for c in range(c0, c1):")
    for i in ax:
        src.append(f"            l{i} = branch[c, {i}]; n{i} = normal[c, {i}]")
        if has_force:
            src.append(f"            f{i} = force[c, {i}]")
    src.append("            fn = " + (" + ".join(f"f{i} * n{i}" for i in ax) if has_force else "normal_force[c]"))
    src.append("            e = np.sqrt(" + " + ".join(f"l{i} * l{i}" for i in ax) + ")")
    src.append("            fn_out[c] = fn; ell_out[c] = e")
    src += [f"            m{i} = fn * n{i}; q{i} = e * n{i}" for i in ax]
    for i in ax:
        for j in ax:
            if has_force:
                src.append(f"            lf{i}{j} += l{i} * f{j}; nf{i}{j} += n{i} * f{j}")
            src.append(f"            lfn{i}{j} += l{i} * m{j}")
            if i <= j:
                src.append(f"            nn{i}{j} += n{i} * n{j}; fnn{i}{j} += m{i} * n{j}; enn{i}{j} += q{i} * n{j}")
    src.append("            sfn += fn; sel += e")
    src += [f"        out[{k}] += {nm}" for k, nm in enumerate(names)]
    namespace = {"np": np}
    exec(compile("\n".join(src), f"<granfabric moment kernel d={d}>", "exec"), namespace)  # generated above, no input
    return _nb.njit(nogil=True)(namespace["kernel"])


def _unpack(flat: np.ndarray, d: int, has_force: bool) -> dict:
    names = _names(d, has_force)
    out = {}
    k = 0
    for kind in _FULL if has_force else ("lfn",):
        out[kind] = flat[k : k + d * d].reshape(d, d).copy()
        k += d * d
    iu = np.triu_indices(d)
    for kind in _SYM:
        m = np.zeros((d, d))
        m[iu] = flat[k : k + len(iu[0])]
        out[kind] = m + np.triu(m, 1).T
        k += len(iu[0])
    out["sfn"], out["sel"] = float(flat[k]), float(flat[k + 1])
    assert k + 2 == len(names)
    return out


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


@dataclasses.dataclass(frozen=True)
class ContactMoments:
    """Sums over all contacts computed in one pass (see :func:`contact_moments`).

    ``lf = sum l (x) f``, ``l_fn_n = sum f_n l (x) n``, ``nn = sum n (x) n``,
    ``fn_nn = sum f_n n (x) n``, ``nf = sum n (x) f``, ``ell_nn = sum |l| n (x) n``,
    ``sum_fn``, ``sum_ell``; ``lf`` and ``nf`` are None without force vectors.
    """

    n: int
    sum_fn: float
    sum_ell: float
    lf: np.ndarray | None
    l_fn_n: np.ndarray
    nn: np.ndarray
    fn_nn: np.ndarray
    nf: np.ndarray | None
    ell_nn: np.ndarray


def contact_moments(branch, normal, force, normal_force, fn_out, ell_out) -> ContactMoments:
    """One pass: fills ``fn_out`` (f . n, or copies ``normal_force``) and
    ``ell_out`` (|l|) and returns the moment sums.
    """
    n, d = branch.shape
    has_force = force is not None
    if USE_NUMBA and n >= COMPILE_MIN:
        flat = np.zeros(len(_names(d, has_force)))
        _compiled_kernel(d, has_force)(
            branch,
            normal,
            force if has_force else np.zeros((0, d)),
            normal_force if not has_force else np.zeros(0),
            fn_out,
            ell_out,
            flat,
        )
        u = _unpack(flat, d, has_force)
        return ContactMoments(
            n,
            u["sfn"],
            u["sel"],
            u.get("lf"),
            u["lfn"],
            u["nn"],
            u["fnn"],
            u.get("nf"),
            u["enn"],
        )
    z = lambda: np.zeros((d, d))  # noqa: E731
    lf, l_fn_n, nn, fn_nn, nf, ell_nn = z(), z(), z(), z(), z(), z()
    sum_fn = sum_ell = 0.0
    for s in range(0, n, CHUNK):
        sl = slice(s, s + CHUNK)
        l, m = branch[sl], normal[sl]
        if force is not None:
            f = force[sl]
            fn = np.einsum("ij,ij->i", f, m, out=fn_out[sl])
            lf += l.T @ f
            nf += m.T @ f
        else:
            fn = normal_force[sl]
            fn_out[sl] = fn
        ell = np.sqrt(np.einsum("ij,ij->i", l, l, out=ell_out[sl]), out=ell_out[sl])
        mfn = m * fn[:, None]
        l_fn_n += l.T @ mfn
        fn_nn += mfn.T @ m
        nn += m.T @ m
        ell_nn += (m * ell[:, None]).T @ m
        sum_fn += float(fn.sum())
        sum_ell += float(ell.sum())
    return ContactMoments(
        n,
        sum_fn,
        sum_ell,
        lf if force is not None else None,
        l_fn_n,
        nn,
        fn_nn,
        nf if force is not None else None,
        ell_nn,
    )


# --------------------------------------------------------------- binned sums
def binned_columns(d: int, has_force: bool) -> int:
    """Number of accumulated columns of :func:`binned_moments` (see its layout)."""
    nsym = d * (d + 1) // 2
    return 1 + 2 * d * d + 2 * nsym + (nsym if has_force else 0)


@cache
def _compiled_binned_kernel(d: int, has_force: bool):
    """Generated kernel: per-bin sums of the per-contact tensors in one pass.

    Columns: ``f_n``; ``l_i f_j`` (d*d; ``f_n l_i n_j`` without force
    vectors); ``f_n l_i n_j`` (d*d); ``n_i n_j`` (i <= j); ``f_n n_i n_j``
    (i <= j); with force vectors ``(n_i f_j + n_j f_i)/2`` (i <= j).
    """
    ax = range(d)
    sym = [(i, j) for i in ax for j in ax if i <= j]
    src = [
        "def kernel(branch, normal, force, normal_force, bins, acc, count):",
        "    for c in range(branch.shape[0]):",
        "        b = bins[c]",
        "        count[b] += 1",
    ]
    for i in ax:
        src.append(f"        l{i} = branch[c, {i}]; n{i} = normal[c, {i}]")
        if has_force:
            src.append(f"        f{i} = force[c, {i}]")
    src.append("        fn = " + (" + ".join(f"f{i} * n{i}" for i in ax) if has_force else "normal_force[c]"))
    src += [f"        m{i} = fn * n{i}" for i in ax]
    if not has_force:
        src += [f"        f{i} = m{i}" for i in ax]
    k = 0
    lines = [f"acc[b, {k}] += fn"]
    k += 1
    for i in ax:
        for j in ax:
            lines.append(f"acc[b, {k}] += l{i} * f{j}")
            k += 1
    for i in ax:
        for j in ax:
            lines.append(f"acc[b, {k}] += l{i} * m{j}")
            k += 1
    for i, j in sym:
        lines.append(f"acc[b, {k}] += n{i} * n{j}")
        k += 1
    for i, j in sym:
        lines.append(f"acc[b, {k}] += m{i} * n{j}")
        k += 1
    if has_force:
        for i, j in sym:
            lines.append(
                f"acc[b, {k}] += n{i} * f{j}" if i == j else f"acc[b, {k}] += 0.5 * (n{i} * f{j} + n{j} * f{i})"
            )
            k += 1
    assert k == binned_columns(d, has_force)
    src += ["        " + ln for ln in lines]
    namespace = {"np": np}
    exec(compile("\n".join(src), f"<granfabric binned kernel d={d}>", "exec"), namespace)  # generated above, no input
    return _nb.njit(nogil=True)(namespace["kernel"])


def binned_moments(branch, normal, force, normal_force, bins, nbins):
    """Compiled per-bin sums (layout of :func:`_compiled_binned_kernel`); None when numba is unavailable.

    Returns ``(count (nbins,), acc (nbins, ncol))`` or None.
    """
    if not USE_NUMBA:
        return None
    d = branch.shape[1]
    has_force = force is not None
    acc = np.zeros((nbins, binned_columns(d, has_force)))
    count = np.zeros(nbins, np.int64)
    _compiled_binned_kernel(d, has_force)(
        branch,
        normal,
        force if has_force else np.zeros((0, d)),
        normal_force if not has_force else np.zeros(0),
        np.ascontiguousarray(bins, dtype=np.int64),
        acc,
        count,
    )
    return count, acc
