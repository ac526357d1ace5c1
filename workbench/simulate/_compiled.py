"""Compiled (numba) time loops of the two schemes: the same formulas as ``schemes.py``.

Why compiled: the exact gain-scheduled run of the paper (n = 100, dt = 1e-5, T = 4, i.e.
400 000 steps, each with a fresh O(n²) kernel solve) leaves about 12 µs per step; a
Python-level loop spends more than that on call overhead alone.  The loop over time, the
kernel recursion (the notebook's, or forward substitution of the project's trapezoid
scheme — the same discrete system ``kernels.kernel_from_samples`` solves by FFT), the
boundary quadrature and the diagnostics all run here.  β is evaluated in the loop for
every plant with a formula: the chebyshev and exponential families by their own code
(``BETA_CHEBYSHEV``, ``BETA_EXPONENTIAL``), any other sympy form — a ``--beta`` formula, the
polynomial family — as a program (``BETA_PROGRAM``: ``_program.lower`` writes it, the stack
machine below runs it over a row of x, its ν-free subtrees evaluated once per run).  Each
β(·, ν) is evaluated once per step and ν; a β that does not read ν once per chunk.  Only the
``gs-operator`` controller (a torch network) and a plant with no sympy form use the numpy
path in ``run.py``, which is also the reference these loops are tested against
(tests/test_simulate.py, tests/test_simulate_program.py).

The loop is resumable: :func:`run_chunk` advances every live row of the state from global
step ``k0`` to ``k1`` in place, so ``run.py`` calls it in chunks of a fraction of a second
(progress bar, Ctrl-C between chunks, nothing finished is lost).  Rows are independent and
run in parallel (``prange``; numba's thread pool, ``NUMBA_NUM_THREADS``); each row's
arithmetic is the same in any thread, so batched = one by one to the last bit.

Controller modes: 0 open, 1 fixed kernel, 2 re-solved per step, 3 table (linear in ν,
end rows held).  Kernel methods: 0 the notebook's recursion, 1 trapezoid (project's).

Accurate scheme on data with a jump: see ``schemes.py`` (the jump of size ``jump[r]`` sits
at node J = n - (k mod n) after step k; ``u[J]`` holds the older, left value).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

BETA_CHEBYSHEV = 0  # p = (gamma, amplitude):          β = A cos((γ+ν) arccos x)
BETA_EXPONENTIAL = 1  # p = (a0, a1, lam0, lam1):      β = (a0+a1ν) exp((lam0+lam1ν) x)
BETA_PROGRAM = 2  # prog, consts, slots: any formula (``_program.lower``; the stack machine below)

PAPER_KAPPA_STEP = 0.01
PICARD = 3
_COS_POLY_MAX = 256.0  # |z| beyond which the vectorisable cos falls back to libm (error < 1e-14 below)


@njit(cache=True, inline="always")
def _trig_poly(z, shift):
    """cos(z - shift·π/2) to ≈1e-14 (absolute) for |z| ≤ _COS_POLY_MAX: reduction mod π/2 and
    Taylor polynomials, branch-free, so numba vectorises a β row (libm's cos is a scalar call).
    shift = 0: cos z; shift = 1: sin z (the quadrant index moves, the reduced argument is the same)."""
    k = math.floor(z * 0.6366197723675814 + 0.5)
    r = (z - k * 1.5707963267948966) - k * 6.123233995736766e-17
    r2 = r * r
    c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 + r2 * (
        -1.0 / 3628800 + r2 * (1.0 / 479001600 + r2 * (-1.0 / 87178291200)))))))
    s = r * (1.0 + r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880 + r2 * (
        -1.0 / 39916800 + r2 * (1.0 / 6227020800 + r2 * (-1.0 / 1307674368000))))))))
    kq = k - shift  # cos(r + kπ/2 - shift·π/2)
    q = kq - 4.0 * math.floor(kq * 0.25)  # kq mod 4 in {0, 1, 2, 3}
    w = q - 2.0 * math.floor(q * 0.5)  # 0: cos-like, 1: sin-like
    h = math.floor((q + 1.0) * 0.5)
    sign = 1.0 - 2.0 * (h - 2.0 * math.floor(h * 0.5))  # + for q = 0, 3; - for q = 1, 2
    return sign * ((1.0 - w) * c + w * s)


@njit(cache=True, inline="always")
def _cos_poly(z):
    """cos z (see :func:`_trig_poly`)."""
    return _trig_poly(z, 0.0)


@njit(cache=True, inline="always")
def _cos(z):
    if abs(z) <= _COS_POLY_MAX:
        return _cos_poly(z)
    return math.cos(z)


@njit(cache=True, inline="always")
def _sin(z):
    if abs(z) <= _COS_POLY_MAX:
        return _trig_poly(z, 1.0)
    return math.sin(z)


# ---------------------------------------------------------------------------
# β as a program (BETA_PROGRAM): a stack machine over rows of x
# ---------------------------------------------------------------------------
#
# A program is an int64 array of (opcode, argument) pairs in postfix order, written by
# ``_program.lower`` from β's sympy tree.  Every row the machine touches lives in one 2-D
# buffer R (:func:`program_buffer`): rows 0 … s-1 are the precomputed ν-free rows ("slots",
# e.g. arccos x, evaluated once per run), row s is x, and row base + p = s + 1 + p is stack
# entry p's own row, so the result lands in R[base].  A stack entry is a scalar (``row[p]``
# = -1; its value in ``sval[p]``: a function of ν and constants only, one flop per
# operation) or the index ``row[p]`` of the row it stands for (x, a slot, or its own row).
# A row operation is one loop over the row, in place in the entry's own row (a reference to
# x or a slot is copied there first), so each loop reads and writes one row of R and numba
# vectorises it; nothing inside allocates or makes an array view (in numba each view costs a
# reference count, about 100 ns per evaluation for this many).  ``program_point`` runs the
# same operations at one node, on scalars (the accurate scheme's fixed point needs β(0, ·)).

OP_CONST = 0  # push consts[arg]                          (scalar)
OP_NU = 1  # push ν                                       (scalar)
OP_X = 2  # push x                                        (row s)
OP_SLOT = 3  # push slots[arg]                            (row arg)
OP_ADD = 10  # a b → a + b
OP_MUL = 11  # a b → a · b
OP_DIV = 12  # a b → a / b
OP_POW = 13  # a b → a ** b  (C pow: NaN for a < 0 and a non-integer b)
OP_SQUARE = 20  # a → a · a
OP_SQRT = 21
OP_EXP = 22
OP_LOG = 23
OP_SIN = 24
OP_COS = 25
OP_TAN = 26
OP_SINH = 27
OP_COSH = 28
OP_TANH = 29
OP_ASIN = 30
OP_ACOS = 31
OP_ATAN = 32
OP_ASINH = 33
OP_ACOSH = 34
OP_ATANH = 35
OP_ERF = 36
OP_FIRST_UNARY = OP_SQUARE


@njit(cache=True, inline="always", error_model="numpy")
def _binary_scalar(op, a, b):
    if op == OP_ADD:
        return a + b
    if op == OP_MUL:
        return a * b
    if op == OP_DIV:
        return a / b
    return a ** b


@njit(cache=True, inline="always", error_model="numpy")
def _unary_scalar(op, a):
    """One of the unary opcodes at a point (libm, or the polynomial cos/sin of the β rows)."""
    if op == OP_SQUARE:
        return a * a
    if op == OP_SQRT:
        return math.sqrt(a)
    if op == OP_EXP:
        return math.exp(a)
    if op == OP_LOG:
        return math.log(a)
    if op == OP_SIN:
        return _sin(a)
    if op == OP_COS:
        return _cos(a)
    if op == OP_TAN:
        return math.tan(a)
    if op == OP_SINH:
        return math.sinh(a)
    if op == OP_COSH:
        return math.cosh(a)
    if op == OP_TANH:
        return math.tanh(a)
    if op == OP_ASIN:
        return math.asin(a)
    if op == OP_ACOS:
        return math.acos(a)
    if op == OP_ATAN:
        return math.atan(a)
    if op == OP_ASINH:
        return math.asinh(a)
    if op == OP_ACOSH:
        return math.acosh(a)
    if op == OP_ATANH:
        return math.atanh(a)
    if op == OP_ERF:
        return math.erf(a)
    return math.nan  # not an opcode (programs are checked by ``program_depth``)


@njit(cache=True, inline="always", fastmath={"nnan", "ninf", "nsz"})
def _max_abs(R, d):
    """max |R[d, i]| (only chooses between the polynomial cos and libm's: a NaN or inf entry
    gives NaN either way)."""
    m = 0.0
    for i in range(R.shape[1]):
        v = abs(R[d, i])
        m = v if v > m else m
    return m


@njit(cache=True, inline="always")
def _own(p, base, R, row):
    """Entry p in its own row base + p (a copy of the x or slot row it refers to); returns that row."""
    d = base + p
    src = row[p]
    if src != d:
        for i in range(R.shape[1]):
            R[d, i] = R[src, i]
        row[p] = d
    return d


@njit(cache=True, inline="always", error_model="numpy")
def _binary_rows(op, p, base, R, sval, row):
    """Entries p, p+1 → entry p (at least one of them a row), in p's own row."""
    n = R.shape[1]
    q = row[p + 1]  # -1 (a scalar), x, a slot, or row base + p + 1: never p's own row
    if row[p] < 0:  # a ∘ B
        a = sval[p]
        d = base + p
        if op == OP_ADD:
            for i in range(n):
                R[d, i] = a + R[q, i]
        elif op == OP_MUL:
            for i in range(n):
                R[d, i] = a * R[q, i]
        elif op == OP_DIV:
            for i in range(n):
                R[d, i] = a / R[q, i]
        else:
            for i in range(n):
                R[d, i] = a ** R[q, i]
        row[p] = d
        return
    d = _own(p, base, R, row)
    if q < 0:  # A ∘ b, in place
        b = sval[p + 1]
        if op == OP_ADD:
            for i in range(n):
                R[d, i] = R[d, i] + b
        elif op == OP_MUL:
            for i in range(n):
                R[d, i] = R[d, i] * b
        elif op == OP_DIV:
            for i in range(n):
                R[d, i] = R[d, i] / b
        else:
            for i in range(n):
                R[d, i] = R[d, i] ** b
    else:  # A ∘ B, in place
        if op == OP_ADD:
            for i in range(n):
                R[d, i] = R[d, i] + R[q, i]
        elif op == OP_MUL:
            for i in range(n):
                R[d, i] = R[d, i] * R[q, i]
        elif op == OP_DIV:
            for i in range(n):
                R[d, i] = R[d, i] / R[q, i]
        else:
            for i in range(n):
                R[d, i] = R[d, i] ** R[q, i]


@njit(cache=True, inline="always", error_model="numpy")
def _unary_rows(op, p, base, R, row):
    """Entry p (a row) → op(entry p), in place in its own row."""
    n = R.shape[1]
    d = _own(p, base, R, row)
    if op == OP_SQUARE:
        for i in range(n):
            R[d, i] = R[d, i] * R[d, i]
    elif op == OP_SQRT:
        for i in range(n):
            R[d, i] = math.sqrt(R[d, i])
    elif (op == OP_COS or op == OP_SIN) and _max_abs(R, d) <= _COS_POLY_MAX:
        shift = 0.0 if op == OP_COS else 1.0
        for i in range(n):
            R[d, i] = _trig_poly(R[d, i], shift)
    else:
        for i in range(n):
            R[d, i] = _unary_scalar(op, R[d, i])


@njit(cache=True, inline="always", error_model="numpy")
def program_eval(prog, consts, nu, R, base, sval, row):
    """R[base] ← the program's value on the row x = R[base - 1] at ν (see the comment above).

    ``R`` from :func:`program_buffer`; ``sval`` (depth,) and ``row`` (depth,) int64 are
    scratch of at least the program's stack depth (:func:`program_depth`).
    """
    n = R.shape[1]
    top = -1
    for pc in range(0, prog.shape[0], 2):
        op = prog[pc]
        arg = prog[pc + 1]
        if op == OP_CONST:
            top += 1
            row[top] = -1
            sval[top] = consts[arg]
        elif op == OP_NU:
            top += 1
            row[top] = -1
            sval[top] = nu
        elif op == OP_X:
            top += 1
            row[top] = base - 1
        elif op == OP_SLOT:
            top += 1
            row[top] = arg
        elif op < OP_FIRST_UNARY:
            top -= 1
            if row[top] < 0 and row[top + 1] < 0:
                sval[top] = _binary_scalar(op, sval[top], sval[top + 1])
            else:
                _binary_rows(op, top, base, R, sval, row)
        elif row[top] < 0:
            sval[top] = _unary_scalar(op, sval[top])
        else:
            _unary_rows(op, top, base, R, row)
    if row[0] < 0:  # a constant β (or one of ν alone)
        v = sval[0]
        for i in range(n):
            R[base, i] = v
    else:
        _own(0, base, R, row)  # x or a slot untouched: copied into R[base]


@njit(cache=True, inline="always", error_model="numpy")
def program_point(prog, consts, nu, R, base, i, sval):
    """The program's value at the one node x_i (the same operations as :func:`program_eval`'s
    rows, element for element, on scalars)."""
    top = -1
    for pc in range(0, prog.shape[0], 2):
        op = prog[pc]
        arg = prog[pc + 1]
        if op == OP_CONST:
            top += 1
            sval[top] = consts[arg]
        elif op == OP_NU:
            top += 1
            sval[top] = nu
        elif op == OP_X:
            top += 1
            sval[top] = R[base - 1, i]
        elif op == OP_SLOT:
            top += 1
            sval[top] = R[arg, i]
        elif op < OP_FIRST_UNARY:
            top -= 1
            sval[top] = _binary_scalar(op, sval[top], sval[top + 1])
        else:
            sval[top] = _unary_scalar(op, sval[top])
    return sval[0]


@njit(cache=True)
def program_buffer(slots, x, depth):
    """(R, base) for :func:`program_eval`: R = [slots; x; depth stack rows], base = len(slots) + 1."""
    s = slots.shape[0]
    n = x.shape[0]
    R = np.empty((s + 1 + depth, n))
    for k in range(s):
        for i in range(n):
            R[k, i] = slots[k, i]
    for i in range(n):
        R[s, i] = x[i]
    return R, s + 1


@njit(cache=True)
def program_depth(prog, n_consts, n_slots):
    """The stack depth a program needs; -1 if it is not a well-formed program (an unknown
    opcode, an argument out of range, an operation on too few entries, not one result)."""
    top = 0
    depth = 0
    if prog.shape[0] % 2 != 0 or prog.shape[0] == 0:
        return -1
    for pc in range(0, prog.shape[0], 2):
        op = prog[pc]
        arg = prog[pc + 1]
        if op == OP_CONST or op == OP_NU or op == OP_X or op == OP_SLOT:
            if (op == OP_CONST and not 0 <= arg < n_consts) or (op == OP_SLOT and not 0 <= arg < n_slots):
                return -1
            top += 1
        elif OP_ADD <= op <= OP_POW:
            if top < 2:
                return -1
            top -= 1
        elif OP_FIRST_UNARY <= op <= OP_ERF:
            if top < 1:
                return -1
        else:
            return -1
        depth = max(depth, top)
    return depth if top == 1 else -1


@njit(cache=True)
def _uses_nu(prog):
    for pc in range(0, prog.shape[0], 2):
        if prog[pc] == OP_NU:
            return True
    return False


@njit(cache=True, fastmath={"reassoc"})
def _finite(a):
    """All of a finite: 0·a_i is 0, or NaN for inf and NaN (a reassociated sum, so it vectorises)."""
    s = 0.0
    for i in range(a.shape[0]):
        s += 0.0 * a[i]
    return s == 0.0


@njit(cache=True)
def _beta_row(code, p, prog, consts, x, theta, nu, out, R, base, sval, row):
    """out ← β(x_i, ν); for a program ``out`` must be R[base], where its result lands."""
    n1 = x.shape[0]
    if code == BETA_CHEBYSHEV:
        m = p[0] + nu
        if abs(m) * 3.1416 <= _COS_POLY_MAX:  # θ = arccos x ∈ [0, π]
            for i in range(n1):
                out[i] = p[1] * _cos_poly(m * theta[i])
        else:
            for i in range(n1):
                out[i] = p[1] * math.cos(m * theta[i])
    elif code == BETA_EXPONENTIAL:
        a = p[0] + p[1] * nu
        lam = p[2] + p[3] * nu
        for i in range(n1):
            out[i] = a * math.exp(lam * x[i])
    else:
        program_eval(prog, consts, nu, R, base, sval, row)


@njit(cache=True)
def _beta_at(code, p, prog, consts, x, theta, i, nu, R, base, sval):
    """β(x_i, ν) (``R``, ``base``, ``sval``: a program's buffer and scratch)."""
    if code == BETA_CHEBYSHEV:
        return p[1] * _cos((p[0] + nu) * theta[i])
    if code == BETA_EXPONENTIAL:
        return (p[0] + p[1] * nu) * math.exp((p[2] + p[3] * nu) * x[i])
    return program_point(prog, consts, nu, R, base, i, sval)


@njit(cache=True, fastmath={"reassoc", "contract"})
def _solve_kernel(b, method, h, out):
    """out ← kernel rows from β samples ``b`` (method 0 notebook, 1 trapezoid)."""
    n1 = b.shape[0]
    out[0] = -b[0]
    if method == 0:
        for i in range(1, n1):
            # Σ_{m=1}^{i-1} κ_{i-m} β_m with four partial sums (independent chains: ~20 % faster)
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            mm = 1
            while mm + 3 < i:
                s0 += out[i - mm] * b[mm]
                s1 += out[i - mm - 1] * b[mm + 1]
                s2 += out[i - mm - 2] * b[mm + 2]
                s3 += out[i - mm - 3] * b[mm + 3]
                mm += 4
            while mm < i:
                s0 += out[i - mm] * b[mm]
                mm += 1
            out[i] = PAPER_KAPPA_STEP * ((s0 + s1) + (s2 + s3)) - b[i]
    else:
        denom = 1.0 - 0.5 * h * b[0]
        k0 = out[0]
        for i in range(1, n1):
            s0 = 0.5 * b[i] * k0
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            j = 1
            while j + 3 < i:
                s0 += b[i - j] * out[j]
                s1 += b[i - j - 1] * out[j + 1]
                s2 += b[i - j - 2] * out[j + 2]
                s3 += b[i - j - 3] * out[j + 3]
                j += 4
            while j < i:
                s0 += b[i - j] * out[j]
                j += 1
            out[i] = (-b[i] + h * ((s0 + s1) + (s2 + s3))) / denom


@njit(cache=True)
def _table_row(table_nu, table, nu, out):
    d = table_nu[1] - table_nu[0]
    last = table_nu.shape[0] - 1
    s = (nu - table_nu[0]) / d
    if s < 0.0:
        s = 0.0
    if s > last:
        s = float(last)
    j = int(math.floor(s))
    if j > last - 1:
        j = last - 1
    w = s - j
    for i in range(out.shape[0]):
        out[i] = (1.0 - w) * table[j, i] + w * table[j + 1, i]


@njit(cache=True)
def _kernel_for(mode, method, h, b, nu, fixed, table_nu, table, kbuf):
    if mode == 1:
        for i in range(kbuf.shape[0]):
            kbuf[i] = fixed[i]
    elif mode == 2:
        _solve_kernel(b, method, h, kbuf)
    else:
        _table_row(table_nu, table, nu, kbuf)


@njit(cache=True)
def _omega_l2(u, h, J, D):
    """(Ω, ‖u‖²) of the piecewise-linear interpolant; a jump D at node 1 ≤ J ≤ n-1 splits the
    trapezoid rule there and is left out of ‖u_x‖² (the broken H¹ norm, see schemes.py)."""
    n1 = u.shape[0]
    sq = u[0] * u[0]
    dx2 = 0.0
    for i in range(1, n1):  # one pass
        ui = u[i]
        sq += ui * ui
        d = ui - u[i - 1]
        dx2 += d * d
    sq -= 0.5 * (u[0] * u[0] + u[n1 - 1] * u[n1 - 1])
    if 1 <= J <= n1 - 2 and D != 0.0:
        uL = u[J]
        uR = uL + D
        sq += 0.5 * (uR * uR - uL * uL)
        dold = u[J + 1] - uL
        dnew = u[J + 1] - uR
        dx2 += dnew * dnew - dold * dold
    l2sq = h * sq
    return u[0] * u[0] + l2sq + dx2 / h, l2sq


@njit(cache=True)
def _record(r, j, u, om, l2sq, U, rec_omega, rec_l2, rec_u0, rec_U, rec_state):
    rec_omega[r, j] = om
    rec_l2[r, j] = math.sqrt(l2sq) if l2sq >= 0.0 else math.nan
    rec_u0[r, j] = u[0]
    rec_U[r, j] = U
    if rec_state.shape[1] > 0:
        for i in range(u.shape[0]):
            rec_state[r, j, i] = u[i]


@njit(cache=True)
def _trap_U(kbuf, u, h, J, D, end):
    """U = h[½ k_n u_0 + Σ_{j=1}^{n-1} k_{n-j} u_j + ½ k_{n-J} D + ½ k_0 u(1⁻)] (jump D at
    1 ≤ J ≤ n-1); u(1⁻) = U (implicit) when ``end`` is NaN, else ``end`` (a jump at x = 1)."""
    n = u.shape[0] - 1
    s = 0.5 * kbuf[n] * u[0]
    for j in range(1, n):
        s += kbuf[n - j] * u[j]
    if 1 <= J <= n - 1:
        s += 0.5 * kbuf[n - J] * D
    if math.isnan(end):
        return h * s / (1.0 - 0.5 * h * kbuf[0])
    return h * (s + 0.5 * kbuf[0] * end)


@njit(cache=True)
def _advance(r, scheme, u, jump, x, theta, code, p, prog, consts, slots, mode, method, fixed, table_nu, table,
             dt, h, k0, k1, stride, blowup_l2, blowup_omega,
             rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done, beta_bad):
    """Row ``r``: steps k0 → k1 (state ``u[r]``, jump ``jump[r]`` updated in place).

    β(·, ν) is evaluated once per step and ν (the paper scheme: ν = u(0,t); the accurate one:
    v = u(0,t) and the fixed point v⁺, plus u(0,m⁺) when the jump arrives at x = 0); the fixed
    point's sweeps need β at x = 0 only.  A program that does not read ν is evaluated once
    per chunk.  A program's non-finite β (``log x`` at x = 0, say) stops the row and records
    the time in ``beta_bad[r]`` (the caller raises, as the numpy loop does).
    """
    n1 = u.shape[1]
    n = n1 - 1
    cur = u[r].copy()
    new = np.empty(n1)
    kbuf = np.empty(n1)
    program = code == BETA_PROGRAM
    depth = max(program_depth(prog, consts.shape[0], slots.shape[0]), 1) if program else 1
    # β rows: for a program, the result rows of two buffers (one for ν = v, one for v⁺)
    Rb, base = program_buffer(slots, x, depth)
    Rn, _ = program_buffer(slots, x, depth)
    b = Rb[base]
    b_new = Rn[base]
    sval = np.empty(depth)
    row = np.zeros(depth, dtype=np.int64)
    frozen = program and not _uses_nu(prog)  # β(x) alone: one evaluation, b_new = b
    if frozen:
        _beta_row(code, p, prog, consts, x, theta, 0.0, b, Rb, base, sval, row)
        for i in range(n1):
            b_new[i] = b[i]
        if not _finite(b):
            beta_bad[r] = k0 * dt
            k1 = k0
    D = jump[r]
    inv_h = 1.0 / h
    eff = effort[r]
    ommax = omega_max[r]
    done = k0
    for step in range(k0, k1):
        if scheme == 0:
            nu = cur[0]
            if not frozen:
                _beta_row(code, p, prog, consts, x, theta, nu, b, Rb, base, sval, row)
                if program and not _finite(b):
                    beta_bad[r] = step * dt
                    break
            U = 0.0
            if mode != 0:
                if mode == 1:  # the fixed row itself, no copy
                    for i in range(n1):
                        U += fixed[n - i] * cur[i]
                elif mode == 3:  # the two table rows around ν, combined after the quadrature
                    d = table_nu[1] - table_nu[0]
                    last = table_nu.shape[0] - 1
                    sv = (nu - table_nu[0]) / d
                    sv = min(max(sv, 0.0), float(last))
                    j = min(int(math.floor(sv)), last - 1)
                    w = sv - j
                    U0 = 0.0
                    U1 = 0.0
                    for i in range(n1):
                        U0 += table[j, n - i] * cur[i]
                        U1 += table[j + 1, n - i] * cur[i]
                    U = (1.0 - w) * U0 + w * U1
                else:
                    _kernel_for(mode, method, h, b, nu, fixed, table_nu, table, kbuf)
                    for i in range(n1):
                        U += kbuf[n - i] * cur[i]
                U *= h
            for i in range(n):
                new[i] = cur[i] + dt * ((cur[i + 1] - cur[i]) * inv_h + nu * b[i])
            new[n] = U
            J = -1
            Urec = U
        else:
            v = cur[0]
            if not frozen:
                _beta_row(code, p, prog, consts, x, theta, v, b, Rb, base, sval, row)
            f0 = b[1] * v
            vn = cur[1] + h * f0
            for _ in range(PICARD):
                b0 = b[0] if frozen else _beta_at(code, p, prog, consts, x, theta, 0, vn, Rb, base, sval)
                vn = cur[1] + 0.5 * h * (f0 + b0 * vn)
            if not frozen:
                _beta_row(code, p, prog, consts, x, theta, vn, b_new, Rn, base, sval, row)
                if program and not (_finite(b) and _finite(b_new)):
                    beta_bad[r] = step * dt
                    break
            for i in range(n):
                new[i] = cur[i + 1] + 0.5 * h * (b[i + 1] * v + b_new[i] * vn)
            J = n - (step % n) - 1  # the jump's node after this step
            if J >= 1:
                U = 0.0
                if mode != 0:
                    _kernel_for(mode, method, h, b_new, vn, fixed, table_nu, table, kbuf)
                    U = _trap_U(kbuf, new, h, J, D, math.nan)
                new[n] = U
                Urec = U
            else:  # the jump reaches x = 0: the boundary law just before and just after it
                vp = vn + D
                Um = 0.0
                Up = 0.0
                new[0] = vp  # u(y, m) for y > 0 is the newer side: its limit at y = 0 is u(0, m⁺)
                if mode != 0:
                    _kernel_for(mode, method, h, b_new, vn, fixed, table_nu, table, kbuf)
                    Um = _trap_U(kbuf, new, h, 0, 0.0, math.nan)  # kernel at u(0, m⁻)
                    if not frozen:
                        _beta_row(code, p, prog, consts, x, theta, vp, b_new, Rn, base, sval, row)
                        if program and not _finite(b_new):
                            beta_bad[r] = step * dt
                            break
                    _kernel_for(mode, method, h, b_new, vp, fixed, table_nu, table, kbuf)
                    Up = _trap_U(kbuf, new, h, 0, 0.0, Um)  # u(1⁻, m⁺) = U(m⁻)
                new[0] = vp
                new[n] = Um
                D = Up - Um
                J = n
                U = Up
                Urec = Up
        tmp = cur
        cur = new
        new = tmp
        done = step + 1
        eff += dt * U * U
        om, l2sq = _omega_l2(cur, h, J, D)
        if not (l2sq <= blowup_l2 * blowup_l2 and om <= blowup_omega):  # catches NaN and inf too
            blew[r] = done * dt
            if math.isfinite(om) and om > ommax:
                ommax = om
            break
        if om > ommax:
            ommax = om
        if done % stride == 0:
            _record(r, done // stride, cur, om, l2sq, Urec, rec_omega, rec_l2, rec_u0, rec_U, rec_state)
    effort[r] = eff
    omega_max[r] = ommax
    steps_done[r] = done
    jump[r] = D
    for i in range(n1):
        u[r, i] = cur[i]


@njit(cache=True)
def run_chunk_serial(scheme, u, jump, x, theta, code, p, prog, consts, slots, mode, method, fixed, table_nu, table,
                     dt, h, k0, k1, stride, blowup_l2, blowup_omega,
                     rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done, beta_bad):
    """:func:`run_chunk` on the calling thread only (one row, or a caller that is itself a
    worker thread: numba's default thread pool must not be entered from two threads)."""
    for r in range(u.shape[0]):
        if math.isnan(blew[r]) and math.isnan(beta_bad[r]):
            _advance(r, scheme, u, jump, x, theta, code, p, prog, consts, slots, mode, method, fixed, table_nu,
                     table, dt, h, k0, k1, stride, blowup_l2, blowup_omega,
                     rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done, beta_bad)


@njit(cache=True, parallel=True)
def run_chunk(scheme, u, jump, x, theta, code, p, prog, consts, slots, mode, method, fixed, table_nu, table,
              dt, h, k0, k1, stride, blowup_l2, blowup_omega,
              rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done, beta_bad):
    """Advance every live row (``blew[r]`` and ``beta_bad[r]`` NaN) of ``u`` from step k0 to k1
    (scheme 0 paper, 1 accurate); β by ``code`` (a family's formula, or ``prog``/``consts``/``slots``)."""
    m = u.shape[0]
    for r in prange(m):
        if math.isnan(blew[r]) and math.isnan(beta_bad[r]):
            _advance(r, scheme, u, jump, x, theta, code, p, prog, consts, slots, mode, method, fixed, table_nu,
                     table, dt, h, k0, k1, stride, blowup_l2, blowup_omega,
                     rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done, beta_bad)
