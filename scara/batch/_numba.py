"""Compiled row loops of the closed forms (numba, ``cache=True``): the ``fast`` backend.

Private: call them through :mod:`scara.batch`, which checks shapes and finiteness.
Each kernel restates, row by row, a formula whose reference is a numpy function (named
in its docstring); the test suite checks every kernel against its reference and
against Pinocchio. Importing this module needs numba.

**Sine and cosine.** numba from the package index has no vectorised libm (SVML), and a
call of libm's ``sin`` or ``cos`` costs about ten times a row's other arithmetic. The
kernels therefore compute both with :func:`sincos`, a branch-free polynomial that the
compiler vectorises:

1. Range reduction: k = round(x 2/pi) and r = x - k pi/2 in [-pi/4, pi/4], with pi/2
   split into three doubles and the products k pi/2 taken by fused multiply-adds
   (LLVM's ``llvm.fma``), so r is accurate to about an ulp of itself even where x is
   next to a multiple of pi/2.
2. Polynomials in z = r^2 on |r| <= pi/4: sin r = r + r^3 P(z), cos r = 1 - z/2 +
   z^2 Q(z), P and Q of degree 5, near-minimax: each interpolates its function at the
   Chebyshev nodes of [0, (pi/4)^2] (``mpmath.chebyfit`` at 60 digits; the test suite
   computes them again and compares), rounded to doubles. Their errors, 2e-17 for P
   and 1e-18 for Q, add at most 0.13 ulp to a result (Taylor polynomials as accurate
   would need two terms more for the sine and one for the cosine).
3. The quadrant k mod 4 picks sin r or cos r and the sign, by selects (no branch).

Against libm, over the whole reduction range |x| <= :data:`FAST_TRIG_LIMIT`
(2^20 pi/2, about 1.6e6 rad), the result is within :data:`SINCOS_ULP` ulp of libm's
(measured over several million inputs, including every double next to a multiple of
pi/2 up to the limit, by the test suite); it is exactly libm's at 0 and at the doubles
nearest pi/2, pi, 3 pi/2. Angles beyond the limit take libm's sin and cos in a second,
rare pass. The sums of angles (theta1 + theta2, ...) come from the angle-addition
formulas, so a row needs the sines and cosines of at most three angles.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_TWO_PI = 2.0 * math.pi

#: pi/2 = _PIO2_1 + _PIO2_2 + _PIO2_3 to about 2^-160: each part is the double nearest
#: what the parts before it leave (the test suite checks them against pi to 60 digits).
_PIO2_1 = float.fromhex("0x1.921fb54442d18p+0")
_PIO2_2 = float.fromhex("0x1.1a62633145c07p-54")
_PIO2_3 = float.fromhex("-0x1.f1976b7ed8fbcp-110")
_TWO_OVER_PI = 2.0 / math.pi
#: Adding and subtracting 1.5 2^52 rounds a double below 2^51 to an integer (ties even).
_ROUND = 1.5 * 2.0**52
#: Largest |angle| [rad] that :func:`sincos` reduces itself (|k| <= 2^20).
FAST_TRIG_LIMIT = 2.0**20 * (math.pi / 2.0)
#: Largest difference from libm's sin and cos over |x| <= FAST_TRIG_LIMIT [ulp of
#: libm's result], measured by the test suite.
SINCOS_ULP = 2.0


#: P(z) = (sin r - r) / r^3 and Q(z) = (cos r - 1 + z/2) / z^2, z = r^2: the
#: coefficients of z^0 ... z^5 (module docstring; they are nearly the Taylor ones,
#: -1/3!, 1/5!, ... and 1/4!, -1/6!, ...).
_S3, _S5, _S7, _S9, _S11, _S13 = (
    -0.16666666666666666,
    0.008333333333330948,
    -0.00019841269836758574,
    2.755731610255244e-06,
    -2.5051131845003624e-08,
    1.5918129294866608e-10,
)
_C4, _C6, _C8, _C10, _C12, _C14 = (
    0.041666666666666664,
    -0.0013888888888887398,
    2.480158729876569e-05,
    -2.7557317271729793e-07,
    2.08761462684032e-09,
    -1.1382632425521717e-11,
)

_FAST = {"contract"}  # the compiler may fuse a * b + c (the polynomials' sums)


def _fma_typer(typingctx: Any, a: Any, b: Any, c: Any) -> Any:  # pragma: no cover - compiled
    """Fused multiply-add a * b + c, rounded once: LLVM's ``llvm.fma.f64``.

    (On a CPU without FMA instructions LLVM computes it exactly in software.)
    """
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        f64 = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [f64], ir.FunctionType(f64, [f64] * 3))
        return builder.call(fn, args)

    return sig, codegen


_fma: Any = intrinsic(_fma_typer)


def _bits_typer(typingctx: Any, x: Any) -> Any:  # pragma: no cover - compiled
    """The IEEE 754 bits of a double as an int64 (LLVM's ``bitcast``; no conversion)."""
    sig = types.int64(types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


_bits: Any = intrinsic(_bits_typer)


def _store4_typer(
    typingctx: Any, array: Any, index: Any, a: Any, b: Any, c: Any, d: Any
) -> Any:  # pragma: no cover - compiled
    """array[index : index + 4] = a, b, c, d as one vector store (a 1-D float64 array).

    The compiler writes a row of scalars as one store each; a 4 x 4 pose is then 16
    stores, more than the sines and cosines take. Nothing is checked: the caller keeps
    index + 4 <= len(array). Any alignment.
    """
    if not (isinstance(array, types.Array) and array.ndim == 1 and array.dtype == types.float64):
        return None
    sig = types.void(array, types.intp, types.float64, types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(
            context, builder, aryty, ary, [args[1]], wraparound=False, boundscheck=False
        )
        vector = ir.VectorType(ir.DoubleType(), 4)
        v = ir.Constant(vector, ir.Undefined)
        for k in range(4):
            v = builder.insert_element(v, args[2 + k], ir.IntType(32)(k))
        builder.store(v, builder.bitcast(ptr, vector.as_pointer())).align = 8
        return context.get_dummy_value()

    return sig, codegen


_store4: Any = intrinsic(_store4_typer)


@njit(inline="always", fastmath=_FAST)
def sincos(x: float) -> tuple[float, float]:  # pragma: no cover - compiled
    """(sin x, cos x) for |x| <= FAST_TRIG_LIMIT, branch-free (module docstring).

    k = round(x 2/pi); r = x - k pi/2 by three fused multiply-adds: x - k _PIO2_1 is
    exact (both are multiples of x's or _PIO2_1's last place and the difference is
    below 1), each of the next two rounds once, relative to r itself. The quadrant
    k mod 4 is read from the bits of t = 1.5 2^52 + k, whose mantissa holds 2^51 + k
    (a float-to-integer conversion would not vectorise: AVX2 has none for int64).
    """
    t = _fma(x, _TWO_OVER_PI, _ROUND)
    k = t - _ROUND
    r = _fma(-k, _PIO2_3, _fma(-k, _PIO2_2, _fma(-k, _PIO2_1, x)))
    z = r * r
    p = _fma(z, _fma(z, _fma(z, _fma(z, _fma(z, _S13, _S11), _S9), _S7), _S5), _S3)
    sin_r = _fma(r * z, p, r)
    p = _fma(z, _fma(z, _fma(z, _fma(z, _fma(z, _C14, _C12), _C10), _C8), _C6), _C4)
    cos_r = _fma(z * z, p, _fma(-0.5, z, 1.0))
    quadrant = _bits(t) & 3
    odd = (quadrant & 1) == 1
    s = cos_r if odd else sin_r
    c = sin_r if odd else cos_r
    s = -s if (quadrant & 2) == 2 else s
    c = -c if ((quadrant + 1) & 2) == 2 else c
    return s, c


@njit(inline="always", fastmath=_FAST)
def _sincos_block(a: np.ndarray, s: np.ndarray, c: np.ndarray, m: int) -> None:  # pragma: no cover
    """s[j], c[j] = sin, cos of a[j] for j < m; libm for the rare |a| > FAST_TRIG_LIMIT."""
    far = False
    for j in range(m):
        s[j], c[j] = sincos(a[j])
        far |= abs(a[j]) > FAST_TRIG_LIMIT
    if far:
        for j in range(m):
            if abs(a[j]) > FAST_TRIG_LIMIT:
                s[j], c[j] = math.sin(a[j]), math.cos(a[j])


@njit(cache=True, nogil=True, fastmath=_FAST)
def sincos_array(x: np.ndarray, s: np.ndarray, c: np.ndarray) -> None:  # pragma: no cover
    """The kernels' sine and cosine of every x (1-D), into s and c: for tests and timing."""
    _sincos_block(x, s, c, x.shape[0])


#: Rows per block: the angles' sines and cosines of a block are computed in one
#: vectorised loop into small buffers (a few kB, in L1), then the rows are written.
BLOCK = 1024
#: Rows per block of FK and the Jacobians, whose rows are mostly stores: a block this
#: small keeps the memory writing the last block's rows while the next one's sines and
#: cosines are computed (with 1024 rows the two alternate and add up; 16 measured
#: fastest at 10^6 rows; 48 and 32 angles, whole vectors).
ROW_BLOCK = 16

#: The exponent field of a double: all ones for infinities and NaN.
_EXPONENT = 0x7FF0000000000000
#: Rows per block of :func:`first_bad_row`.
_CHECK_BLOCK = 512


@njit(cache=True, nogil=True)
def first_bad_row(q: np.ndarray, col: int, bound: float) -> int:  # pragma: no cover - compiled
    """The first row of q holding NaN or infinity or |q[row, col]| > bound, else -1.

    q is C-contiguous (N, w). The batch kernels' input check in one pass (numpy's
    isfinite and the column's max and min are three): a block's exponent fields are
    tested in one vectorised loop, and only a block that fails is searched for its row.
    """
    n, w = q.shape
    flat = q.reshape(n * w)
    for start in range(0, n, _CHECK_BLOCK):
        stop = min(n, start + _CHECK_BLOCK)
        bad = False
        for k in range(start * w, stop * w):
            bad |= (_bits(flat[k]) & _EXPONENT) == _EXPONENT
        for i in range(start, stop):
            bad |= abs(q[i, col]) > bound
        if bad:
            for i in range(start, stop):
                for k in range(w):
                    if not math.isfinite(q[i, k]):
                        return i
                if abs(q[i, col]) > bound:
                    return i
    return -1


@njit(cache=True, nogil=True)
def _wrap(angle: float) -> float:  # pragma: no cover - compiled
    """Into (-pi, pi], as :func:`scara.kinematics.closed_form.wrap_angle`."""
    wrapped = math.pi - ((math.pi - angle) % _TWO_PI)
    return math.pi if wrapped <= -math.pi else wrapped  # a rounding can give -pi


@njit(cache=True, nogil=True, fastmath=_FAST)
def fk(q: np.ndarray, c: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """T_base_tool of each row, as :func:`scara.kinematics.closed_form.forward_kinematics`.

    c = (a1, a2, h, theta1 offset, theta2 offset, theta3 offset, theta4, d4 offset).
    t1 = q1 + o1, t2 = q2 + o2 and t3 = q3 + o3 - theta4: t12 = t1 + t2 and the yaw
    psi = t12 + t3 by angle addition. Each row of T is one vector store.
    """
    a1, a2, h, o1, o2, o3, t4, d4off = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    a = np.empty(3 * ROW_BLOCK)
    s, cs = np.empty(3 * ROW_BLOCK), np.empty(3 * ROW_BLOCK)
    n = q.shape[0]
    flat = out.reshape(16 * n)
    for start in range(0, n, ROW_BLOCK):
        m = min(ROW_BLOCK, n - start)
        for j in range(m):
            a[3 * j] = q[start + j, 0] + o1
            a[3 * j + 1] = q[start + j, 1] + o2
            a[3 * j + 2] = q[start + j, 2] + o3 - t4
        _sincos_block(a, s, cs, 3 * m)
        for j in range(m):
            s1, s2, s3 = s[3 * j], s[3 * j + 1], s[3 * j + 2]
            c1, c2, c3 = cs[3 * j], cs[3 * j + 1], cs[3 * j + 2]
            c12, s12 = c1 * c2 - s1 * s2, s1 * c2 + c1 * s2
            cp, sp = c12 * c3 - s12 * s3, s12 * c3 + c12 * s3
            b = 16 * (start + j)
            _store4(flat, b, cp, sp, 0.0, a1 * c1 + a2 * c12)
            _store4(flat, b + 4, sp, -cp, 0.0, a1 * s1 + a2 * s12)
            _store4(flat, b + 8, 0.0, 0.0, -1.0, h - (q[start + j, 3] + d4off))
            _store4(flat, b + 12, 0.0, 0.0, 0.0, 1.0)


@njit(cache=True, nogil=True, fastmath=_FAST)
def jacobian(
    q: np.ndarray, c: np.ndarray, kind: int, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Tool-origin Jacobians of each row, as :mod:`scara.kinematics.jacobian`.

    kind 0: J_base (6, 4), :func:`~scara.kinematics.jacobian.geometric_jacobian`;
    1: J_tool (6, 4), :func:`~scara.kinematics.jacobian.tool_jacobian`; 2: J_task
    (4, 4), rows x, y, z, yaw, :func:`~scara.kinematics.jacobian.task_jacobian`. c as
    for :func:`fk`. J_base and J_task need t1 and t2 (t12 by angle addition); J_tool
    needs beta = psi - t12 = t3 and alpha = psi - t1 = t2 + t3. Each row of J (zeros
    included) is one vector store.
    """
    a1, a2, o1, o2, o3, t4 = c[0], c[1], c[3], c[4], c[5], c[6]
    a = np.empty(2 * ROW_BLOCK)
    s, cs = np.empty(2 * ROW_BLOCK), np.empty(2 * ROW_BLOCK)
    n = q.shape[0]
    width = out.shape[1] * out.shape[2]
    flat = out.reshape(width * n)
    z_rate = 1.0 if kind == 1 else -1.0  # dz/dd4: -1 in base axes, +1 in the tool's (down)
    yaw_rate = -1.0 if kind == 1 else 1.0
    for start in range(0, n, ROW_BLOCK):
        m = min(ROW_BLOCK, n - start)
        for j in range(m):
            if kind == 1:
                a[2 * j] = q[start + j, 1] + o2
                a[2 * j + 1] = q[start + j, 2] + o3 - t4
            else:
                a[2 * j] = q[start + j, 0] + o1
                a[2 * j + 1] = q[start + j, 1] + o2
        _sincos_block(a, s, cs, 2 * m)
        for j in range(m):
            sa, sb, ca, cb = s[2 * j], s[2 * j + 1], cs[2 * j], cs[2 * j + 1]
            if kind == 1:  # a = t2, b = t3: beta = t3, alpha = t2 + t3
                s_alpha, c_alpha = sa * cb + ca * sb, ca * cb - sa * sb
                j00, j01 = a1 * s_alpha + a2 * sb, a2 * sb
                j10, j11 = -(a1 * c_alpha + a2 * cb), -a2 * cb
            else:  # a = t1, b = t2: t12 = t1 + t2
                s12, c12 = sa * cb + ca * sb, ca * cb - sa * sb
                j00, j01 = -a1 * sa - a2 * s12, -a2 * s12
                j10, j11 = a1 * ca + a2 * c12, a2 * c12
            b = width * (start + j)
            _store4(flat, b, j00, j01, 0.0, 0.0)
            _store4(flat, b + 4, j10, j11, 0.0, 0.0)
            _store4(flat, b + 8, 0.0, 0.0, 0.0, z_rate)
            if kind == 2:  # the yaw row
                _store4(flat, b + 12, yaw_rate, yaw_rate, yaw_rate, 0.0)
            else:  # the rotation rows: x and y zero, z the yaw's
                _store4(flat, b + 12, 0.0, 0.0, 0.0, 0.0)
                _store4(flat, b + 16, 0.0, 0.0, 0.0, 0.0)
                _store4(flat, b + 20, yaw_rate, yaw_rate, yaw_rate, 0.0)


@njit(cache=True, nogil=True)
def _wrap_near(angle: float) -> float:  # pragma: no cover - compiled
    """:func:`_wrap` for the angles IK makes, a few turns at most: no division.

    Within 3 pi of zero one add or subtract of 2 pi lands in (-pi, pi] (rounded like
    the reference's fmod to an ulp of 2 pi); anything farther takes :func:`_wrap`.
    """
    if -math.pi < angle <= math.pi:
        return angle
    if math.pi < angle <= 3.0 * math.pi:
        wrapped = angle - _TWO_PI
    elif -3.0 * math.pi < angle <= -math.pi:
        wrapped = angle + _TWO_PI
    else:
        return _wrap(angle)
    if wrapped <= -math.pi:
        return math.pi
    return min(wrapped, math.pi)


@njit(cache=True, nogil=True)
def ik(
    pose: np.ndarray,
    c: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    q: np.ndarray,
    reachable: np.ndarray,
    singular: np.ndarray,
    within: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Both branches of each row, as :func:`scara.kinematics.closed_form.inverse_kinematics_batch`.

    c = (a1, a2, h, theta offsets 1-3, theta4, d4 offset, d4 lower, d4 upper, reach
    tolerance, merge tolerance). The branches share cos t2 = c2, have sin t2 =
    +-sqrt((1 - c2)(1 + c2)) and t1 = phi -+ beta with one beta = atan2(a2 |s2|,
    a1 + a2 c2) (atan2 is odd in its first argument), so one acos and two atan2 do
    both branches.
    """
    a1, a2, h, o1, o2, o3, t4, d4off = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    d4lo, d4hi, reach_tol, merge_tol = c[8], c[9], c[10], c[11]
    r_min, r_max = abs(a1 - a2), a1 + a2
    for i in range(pose.shape[0]):
        x, y, z, yaw = pose[i, 0], pose[i, 1], pose[i, 2], pose[i, 3]
        r2 = x * x + y * y
        r = math.sqrt(r2)
        d4 = h - z - d4off
        ok = r >= r_min - reach_tol and r <= r_max + reach_tol and d4 >= d4lo and d4 <= d4hi
        c2 = min(1.0, max(-1.0, (r2 - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)))
        t2 = math.acos(c2)
        near_zero, near_pi = t2 < merge_tol, math.pi - t2 < merge_tol
        if near_zero:
            t2, c2 = 0.0, 1.0
        elif near_pi:
            t2, c2 = math.pi, -1.0
        edge = near_zero or near_pi
        s2 = math.sqrt(max(0.0, (1.0 - c2) * (1.0 + c2)))  # 1 - c2 exact near c2 = 1
        phi = math.atan2(y, x)
        beta = math.atan2(a2 * s2, a1 + a2 * c2)
        for k in range(2):
            sign = 1.0 if (edge or k == 0) else -1.0
            t2k = sign * t2
            t1 = phi - sign * beta
            t3 = yaw + t4 - t1 - t2k
            for j in range(3):
                angle = (t1, t2k, t3)[j] - (o1, o2, o3)[j]
                a = _wrap_near(angle)
                if not (lower[j] <= a <= upper[j]):
                    if lower[j] <= a + _TWO_PI <= upper[j]:
                        a += _TWO_PI
                    elif lower[j] <= a - _TWO_PI <= upper[j]:
                        a -= _TWO_PI
                q[i, k, j] = a if ok else math.nan
            q[i, k, 3] = d4 if ok else math.nan
            for j in range(4):
                v = q[i, k, j]
                within[i, k, j] = lower[j] <= v <= upper[j]
        reachable[i] = ok
        singular[i] = edge and ok


@njit(cache=True, nogil=True, fastmath=_FAST)
def inverse_dynamics(
    q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, c: np.ndarray, tau: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Joint torques M ddq + V + G of each row, as :func:`scara.dynamics.lagrange.inverse_dynamics`.

    c = (a1, a2, theta offsets 1-3, F1 (2), F2 (2), W34 (2), C11, C22, C33, m4,
    gravity (3)); the names are those of :mod:`scara.dynamics`' derivation.
    """
    a1, a2, o1, o2, o3 = c[0], c[1], c[2], c[3], c[4]
    F1x, F1y, F2x, F2y, Wx, Wy = c[5], c[6], c[7], c[8], c[9], c[10]
    C11, C22, C33, m4, gx, gy, gz = c[11], c[12], c[13], c[14], c[15], c[16], c[17]
    a, s, cs = np.empty(3 * BLOCK), np.empty(3 * BLOCK), np.empty(3 * BLOCK)
    n = q.shape[0]
    for start in range(0, n, BLOCK):
        m = min(BLOCK, n - start)
        for j in range(m):
            a[3 * j] = q[start + j, 0] + o1
            a[3 * j + 1] = q[start + j, 1] + o2
            a[3 * j + 2] = q[start + j, 2] + o3
        _sincos_block(a, s, cs, 3 * m)
        for j in range(m):
            i = start + j
            st1, s2, s3 = s[3 * j], s[3 * j + 1], s[3 * j + 2]
            ct1, c2, c3 = cs[3 * j], cs[3 * j + 1], cs[3 * j + 2]
            # the sums of angles by angle addition
            c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
            ct12, st12 = ct1 * c2 - st1 * s2, st1 * c2 + ct1 * s2
            ct123, st123 = ct12 * c3 - st12 * s3, st12 * c3 + ct12 * s3
            # f(t; F) = Fx cos t - Fy sin t and its derivative -Fx sin t - Fy cos t
            P, dP = a1 * (F2x * c2 - F2y * s2), a1 * (-F2x * s2 - F2y * c2)
            Q, dQ = a1 * (Wx * c23 - Wy * s23), a1 * (-Wx * s23 - Wy * c23)
            S, dS = a2 * (Wx * c3 - Wy * s3), a2 * (-Wx * s3 - Wy * c3)
            m11 = C11 + 2.0 * (P + Q + S)
            m12 = C22 + P + Q + 2.0 * S
            m13 = C33 + Q + S
            m22 = C22 + 2.0 * S
            m23 = C33 + S
            w1, w2, w3 = dq[i, 0], dq[i, 1], dq[i, 2]
            b1, b2, b3 = ddq[i, 0], ddq[i, 1], ddq[i, 2]
            # V_i = sum_jk c_ijk dq_j dq_k with the non-zero Christoffel symbols of the
            # module docstring of scara.dynamics (c_ijk = c_ikj).
            pq, qs = dP + dQ, dQ + dS
            v1 = pq * (w2 * w2 + 2.0 * w1 * w2) + qs * (w3 * w3 + 2.0 * w1 * w3 + 2.0 * w2 * w3)
            v2 = -pq * w1 * w1 + dS * (w3 * w3 + 2.0 * w1 * w3 + 2.0 * w2 * w3)
            v3 = -qs * w1 * w1 - dS * (w2 * w2 + 2.0 * w1 * w2)
            # G_j = g_x Phi_j,y - g_y Phi_j,x, Phi_j the first moment about joint j's axis
            p3x, p3y = Wx * ct123 - Wy * st123, Wx * st123 + Wy * ct123
            p2x, p2y = F2x * ct12 - F2y * st12 + p3x, F2x * st12 + F2y * ct12 + p3y
            p1x, p1y = F1x * ct1 - F1y * st1 + p2x, F1x * st1 + F1y * ct1 + p2y
            tau[i, 0] = m11 * b1 + m12 * b2 + m13 * b3 + v1 + gx * p1y - gy * p1x
            tau[i, 1] = m12 * b1 + m22 * b2 + m23 * b3 + v2 + gx * p2y - gy * p2x
            tau[i, 2] = m13 * b1 + m23 * b2 + C33 * b3 + v3 + gx * p3y - gy * p3x
            tau[i, 3] = m4 * ddq[i, 3] + m4 * gz
