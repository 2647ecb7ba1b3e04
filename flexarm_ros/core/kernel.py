"""The compiled twin of chain.py's per-step path (numba): M(Q), h(Q, Q̇), one α-step, the outputs.

chain.py stays the readable statement of the physics; this module spells the
same equations so that one fixed step of the two-link arm costs a few µs
instead of ~300 µs of numpy calls. test/test_kernel.py checks it against
chain.py / integrators.py on random states for every model variant.

Why it is fast, besides being compiled: the partial velocities of every
mass point k of link i are

    J_x,k = JO_x − v_k a_i + E L_x,k,     J_y,k = JO_y + X_k a_i + E L_y,k,
    L_x,k = [φ_s(x_k), −H_k q_v],         L_y,k = [0, φ_v(x_k)],

i.e. a point-dependent combination c_k = (1, 0, −v_k) / (0, 1, X_k) of the
three link-wide rows W = [JO_x; JO_y; a_i] plus a link-local part L_k (E puts
it in the link's columns). So Σ m_k J_kᵀJ_k = Wᵀ A W + Wᵀ B Eᵀ + E Bᵀ W + E D Eᵀ
with A (3×3), B (3×n_l), D (n_l×n_l) point sums; the nd×nd work is done once
per link instead of once per point. The constant parts of D (Σ m φφᵀ) are
precomputed. The per-point loops run over n_s and n_v (2 and 4 for the
shipped arms): the sweep is compiled once more for the shape SHAPE with
those bounds as constants, which LLVM unrolls (1.6× faster a step here, the
same sums in the same order: bit for bit the generic body's, tested).

Everything constant is packed once into one float array and one int array
(:class:`PackedModel`), so a call crosses the Python/numba boundary with a
handful of arguments. The step releases the GIL (nogil), so the ROS executor
runs while the simulator steps. Compiled code is cached on disk (numba's
cache: beside this file, or a per-user directory when the install prefix is
read-only; NUMBA_CACHE_DIR overrides).
"""
from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

try:  # the kernel is optional: without numba, chain.py's numpy path runs
    if os.environ.get("FLEXARM_KERNEL", "1") == "0":
        raise ImportError("disabled by FLEXARM_KERNEL=0")
    import numba
    from numba import njit
    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None
    AVAILABLE = False

    def njit(*a, **k):
        return (lambda f: f) if not (a and callable(a[0])) else a[0]

# strict IEEE arithmetic (no fastmath): measured no faster here, and the fault checks rely on NaN/Inf
_JIT = dict(cache=True, nogil=True, fastmath=False, boundscheck=False, error_model="numpy")

# step modes
TORQUE, PRESCRIBED, SERVO = 0, 1, 2
#: the rows of a step's command (CMD_ROWS, N), one column per joint, by name (numba reads them as constants)
C_TAU = 0                                         #: τ, N m (TORQUE)
C_THETA, C_THETA_DOT, C_THETA_DDOT = 1, 2, 3      #: θ rad, θ̇ rad/s, θ̈ rad/s² at the step's end (PRESCRIBED)
C_THETA_D, C_THETA_D_DOT, C_TAU_FF = 4, 5, 6      #: the servo's set-point θ_d, θ̇_d and feed-forward τ_ff (SERVO)
C_KP, C_KD, C_LIMIT = 7, 8, 9                     #: its gains N m/rad, N m s/rad and |τ| limit N m (0: none)
C_FRICTION, C_OMEGA_S = 10, 11                    #: the joint friction's level N m (0: none), its zone ω_s rad/s
CMD_ROWS = 12
# step status codes
OK, UNCONVERGED, NONFINITE, DIVERGED = 0, 1, 2, 3

# ---------------------------------------------------------------- packing layout
# int header: counts and the start of every float block
I_N, I_ND, I_PMAX, I_NSMAX, I_NVMAX, I_NEMAX, I_STIFF, I_MAXIT, I_LINKS = range(9)
# per link (after the header): P, n_s, n_v, n_e, offset; then the float blocks' start offsets
LINK_INTS = 5
# float blocks, in this order
(F_SCAL, F_X, F_M, F_PHS, F_PHV, F_H, F_DSS, F_DVV, F_SLOPE, F_ROOT, F_LEN, F_ALPHA, F_MROT, F_K, F_C,
 F_SCONST, F_TIPROW, F_TIPDEF) = range(18)
N_BLOCKS = 18
# scalars block
S_G, S_H, S_AM, S_AF, S_BETA, S_GAMMA, S_CQ, S_CV, S_TOL, S_DIVLIM = range(10)
N_SCAL = 10


def output_layout(N: int) -> dict:
    """Slices of the flat output vector of :func:`step` / :func:`outputs` (N joints)."""
    names = [("tau", N), ("tip_u", N), ("tip_v", N), ("tip_slope", N), ("root_axial", N), ("root_moment", N),
             ("root_shear", N), ("tip_position", 2), ("tip_angle", 1), ("tip_acceleration", 2),
             ("fault_link", 1), ("fault_ratio", 1), ("iterations", 1)]
    out, k = {}, 0
    for name, n in names:
        out[name] = slice(k, k + n)
        k += n
    out["size"] = k
    return out


class PackedModel:
    """The constant data of a ChainModel (and of a stepper's coefficients) in two flat arrays.

    What it reads (duck-typed, so that kernel.py imports neither module: chain and integrators import
    it): of the model ``links`` (each ``all_rows`` with P, x, m2, G, H; ``n_s``, ``n_v``, ``n_e``,
    ``slope``, ``root_axial``, ``root_moment``, ``root_shear``), ``layout`` (``n_joints``,
    ``link_offsets``), ``n_dof``, ``gravity``, ``stiffening``, ``link_lengths``, ``alpha_rows``,
    ``M_rot``, ``K``, ``C``, ``tip_angle_row``, ``tip_deflection_rows``; of the stepper (a
    GeneralizedAlpha) ``dt``, ``alpha_m``, ``alpha_f``, ``beta``, ``gamma``, ``c_q``, ``c_v``, ``tol``,
    ``divergence_limit``, ``S_const``, ``max_iterations``.
    """

    def __init__(self, model, stepper=None):
        links = model.links
        N, nd = model.layout.n_joints, model.n_dof
        Pmax = max(lk.all_rows.P for lk in links)
        nsmax = max(lk.n_s for lk in links)
        nvmax = max(lk.n_v for lk in links)
        nemax = max(lk.n_e for lk in links)
        blocks = [None] * N_BLOCKS
        scal = np.zeros(N_SCAL)
        scal[S_G] = model.gravity
        if stepper is not None:
            scal[S_H], scal[S_AM], scal[S_AF] = stepper.dt, stepper.alpha_m, stepper.alpha_f
            scal[S_BETA], scal[S_GAMMA] = stepper.beta, stepper.gamma
            scal[S_CQ], scal[S_CV] = stepper.c_q, stepper.c_v
            scal[S_TOL], scal[S_DIVLIM] = stepper.tol, stepper.divergence_limit
        blocks[F_SCAL] = scal
        X = np.zeros((N, Pmax))
        Mp = np.zeros((N, Pmax))
        PHS = np.zeros((N, Pmax, nsmax))
        PHV = np.zeros((N, Pmax, nvmax))
        H = np.zeros((N, Pmax, nvmax, nvmax))
        DSS = np.zeros((N, nsmax, nsmax))
        DVV = np.zeros((N, nvmax, nvmax))
        SLOPE = np.zeros((N, nemax))
        ROOT = np.zeros((N, 3, nemax))
        for i, lk in enumerate(links):
            r = lk.all_rows
            P, ns, nv = r.P, lk.n_s, lk.n_v
            X[i, :P] = r.x
            Mp[i, :P] = r.m2[:P]
            PHS[i, :P, :ns] = r.G[:P, :ns]
            PHV[i, :P, :nv] = r.G[P:, ns:]
            H[i, :P, :nv, :nv] = r.H
            m = r.m2[:P]
            DSS[i, :ns, :ns] = (r.G[:P, :ns] * m[:, None]).T @ r.G[:P, :ns]
            DVV[i, :nv, :nv] = (r.G[P:, ns:] * m[:, None]).T @ r.G[P:, ns:]
            SLOPE[i, :lk.n_e] = lk.slope
            ROOT[i, 0, :lk.n_e] = lk.root_axial
            ROOT[i, 1, :lk.n_e] = lk.root_moment
            ROOT[i, 2, :lk.n_e] = lk.root_shear
        blocks[F_X], blocks[F_M], blocks[F_PHS], blocks[F_PHV], blocks[F_H] = X, Mp, PHS, PHV, H
        blocks[F_DSS], blocks[F_DVV], blocks[F_SLOPE], blocks[F_ROOT] = DSS, DVV, SLOPE, ROOT
        blocks[F_LEN] = model.link_lengths
        blocks[F_ALPHA] = model.alpha_rows
        blocks[F_MROT] = model.M_rot
        blocks[F_K] = model.K
        blocks[F_C] = model.C
        blocks[F_SCONST] = stepper.S_const if stepper is not None else np.zeros((nd, nd))
        blocks[F_TIPROW] = model.tip_angle_row
        blocks[F_TIPDEF] = model.tip_deflection_rows
        starts, k = [], 0
        for b in blocks:
            starts.append(k)
            k += b.size
        starts.append(k)
        self.f = np.concatenate([np.ascontiguousarray(b, dtype=float).ravel() for b in blocks])
        ints = [N, nd, Pmax, nsmax, nvmax, nemax, int(bool(model.stiffening)),
                stepper.max_iterations if stepper is not None else 1]
        for i, lk in enumerate(links):
            ints += [lk.all_rows.P, lk.n_s, lk.n_v, lk.n_e, model.layout.link_offsets[i]]
        self.i = np.array(ints + starts, dtype=np.int64)
        self.N, self.nd = N, nd
        self.layout = output_layout(N)


# ---------------------------------------------------------------- kernel helpers (numba)
@njit(**_JIT)
def _blk(f, ic, b):
    bs = I_LINKS + LINK_INTS * ic[I_N]
    return f[ic[bs + b]:ic[bs + b + 1]]


#: the links' shape (n_s, n_v) the sweep is compiled for with its loop bounds known (unrolled: 1.6× faster a
#: step): every shipped arm's but the paper's basis, eigen+static with 2 modes (2, 4); others run the generic
#: body. Each shape adds about half of the kernel's compile time (docs/benchmarks.md), hence one shape only
SHAPE = (2, 4)


@njit(inline="always", **{**_JIT, "cache": False})
def _link_blocks(f, ic):
    """The sweeps' model data as views of the packed blocks: (g, X (N, Pmax), m (N, Pmax), φ_s (N, Pmax, nsmax),
    φ_v (N, Pmax, nvmax), H (N, Pmax, nvmax, nvmax), D_ss, D_vv, slope (N, nemax), α rows (N, nd))."""
    N, nd, Pmax, nsmax, nvmax = ic[I_N], ic[I_ND], ic[I_PMAX], ic[I_NSMAX], ic[I_NVMAX]
    return (_blk(f, ic, F_SCAL)[S_G], _blk(f, ic, F_X).reshape((N, Pmax)), _blk(f, ic, F_M).reshape((N, Pmax)),
            _blk(f, ic, F_PHS).reshape((N, Pmax, nsmax)), _blk(f, ic, F_PHV).reshape((N, Pmax, nvmax)),
            _blk(f, ic, F_H).reshape((N, Pmax, nvmax, nvmax)), _blk(f, ic, F_DSS).reshape((N, nsmax, nsmax)),
            _blk(f, ic, F_DVV).reshape((N, nvmax, nvmax)), _blk(f, ic, F_SLOPE).reshape((N, ic[I_NEMAX])),
            _blk(f, ic, F_ALPHA).reshape((N, nd)))


@njit(**_JIT)
def _sweep(f, ic, Q, Qd, assemble, M, h, tip):
    """Assemble M (nd, nd) and h (nd,) (assemble) and fill tip (N, 6 + 2 nd + 2) per link:
    [α, X(L), v(L), a_x(L), a_y(L), ω, J_x(L) (nd), J_y(L) (nd)] in the link's body frame.
    The same arithmetic in the same order whether it takes :data:`SHAPE`'s body or the generic one: bit for bit."""
    N = ic[I_N]
    ns, nv = ic[I_LINKS + 1], ic[I_LINKS + 2]
    for i in range(1, N):
        if ic[I_LINKS + LINK_INTS * i + 1] != ns or ic[I_LINKS + LINK_INTS * i + 2] != nv:
            ns = -1
    if ns == SHAPE[0] and nv == SHAPE[1]:
        _sweep_links(f, ic, Q, Qd, assemble, M, h, tip, SHAPE[0], SHAPE[1])
    else:
        _sweep_links(f, ic, Q, Qd, assemble, M, h, tip, -1, -1)


@njit(inline="always", **{**_JIT, "cache": False})
def _sweep_links(f, ic, Q, Qd, assemble, M, h, tip, ns_c, nv_c):
    """:func:`_sweep`'s body, inlined into it once per shape: every link's n_s = ns_c, n_v = nv_c (constants
    there, so that the per-point loops have known bounds), or, where they are −1, each link's own."""
    N = ic[I_N]
    nd = ic[I_ND]
    nsmax, nvmax = ic[I_NSMAX], ic[I_NVMAX]
    stiff = ic[I_STIFF] != 0
    g, X_, M_, PHS, PHV, HH, DSS, DVV, SLOPE, AR = _link_blocks(f, ic)
    if assemble:
        MR = _blk(f, ic, F_MROT).reshape((nd, nd))
        K = _blk(f, ic, F_K).reshape((nd, nd))
        C = _blk(f, ic, F_C).reshape((nd, nd))
        M[:, :] = MR
        for p in range(nd):
            s = 0.0
            for q in range(nd):
                s += K[p, q] * Q[q] + C[p, q] * Qd[q]
            h[p] = s
    JOx = np.zeros(nd)
    JOy = np.zeros(nd)
    aOx = 0.0
    aOy = 0.0
    nlmax = nsmax + nvmax
    Hq = np.empty(nvmax)
    Hqd = np.empty(nvmax)
    B = np.empty((3, nlmax))
    D = np.empty((nlmax, nlmax))
    d = np.empty(nlmax)
    Lx = np.empty(nlmax)
    Ly = np.empty(nlmax)
    W = np.empty((3, nd))
    AW = np.empty((3, nd))
    for i in range(N):
        base = I_LINKS + LINK_INTS * i
        P, ne, o = ic[base], ic[base + 3], ic[base + 4]
        ns = ns_c if ns_c >= 0 else ic[base + 1]
        nv = nv_c if nv_c >= 0 else ic[base + 2]
        nl = ns + nv
        alpha = 0.0
        omega = 0.0
        for q in range(nd):
            alpha += AR[i, q] * Q[q]
            omega += AR[i, q] * Qd[q]
        w2 = omega * omega
        sa = np.sin(alpha)
        ca = np.cos(alpha)
        mt = 0.0
        smv = 0.0
        smX = 0.0
        sm2 = 0.0
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        for r in range(3):
            for j in range(nl):
                B[r, j] = 0.0
        for j in range(nl):
            d[j] = 0.0
            for l in range(nl):
                D[j, l] = 0.0
        k0 = 0 if assemble else P - 1
        Xt = vt = axt = ayt = 0.0
        qs = Q[o:o + ns]
        qsd = Qd[o:o + ns]
        qv = Q[o + ns:o + ns + nv]
        qvd = Qd[o + ns:o + ns + nv]
        for k in range(k0, P):
            m = M_[i, k]
            phs = PHS[i, k]
            phv = PHV[i, k]
            us = 0.0
            usd = 0.0
            for j in range(ns):
                us += phs[j] * qs[j]
                usd += phs[j] * qsd[j]
            v = 0.0
            vd = 0.0
            for j in range(nv):
                v += phv[j] * qv[j]
                vd += phv[j] * qvd[j]
            X = X_[i, k] + us
            Xd = usd
            qdHqd = 0.0
            if stiff:
                Hk = HH[i, k]
                qHq = 0.0
                qHqd = 0.0
                for j in range(nv):
                    s1 = 0.0
                    s2 = 0.0
                    for l in range(nv):
                        s1 += Hk[j, l] * qv[l]
                        s2 += Hk[j, l] * qvd[l]
                    Hq[j] = s1
                    Hqd[j] = s2
                    qHq += qv[j] * s1
                    qHqd += qv[j] * s2
                    qdHqd += qvd[j] * s2
                X -= 0.5 * qHq
                Xd -= qHqd
            ax = aOx - w2 * X - 2.0 * omega * vd - qdHqd
            ay = aOy - w2 * v + 2.0 * omega * Xd
            if k == P - 1:
                Xt, vt, axt, ayt = X, v, ax, ay
                for j in range(ns):
                    Lx[j] = phs[j]
                    Ly[j] = 0.0
                for j in range(nv):
                    Lx[ns + j] = -Hq[j] if stiff else 0.0
                    Ly[ns + j] = phv[j]
            if assemble:
                gx = ax
                gy = ay
                if g != 0.0:
                    gx += g * sa
                    gy += g * ca
                mt += m
                smv += m * v
                smX += m * X
                sm2 += m * (v * v + X * X)
                b0 += m * gx
                b1 += m * gy
                b2 += m * (X * gy - v * gx)
                for j in range(ns):
                    ph = m * phs[j]
                    B[0, j] += ph
                    B[2, j] -= v * ph
                    d[j] += ph * gx
                for j in range(nv):
                    pv = m * phv[j]
                    B[1, ns + j] += pv
                    B[2, ns + j] += X * pv
                    d[ns + j] += pv * gy
                if stiff:
                    for j in range(nv):
                        mh = m * Hq[j]
                        B[0, ns + j] -= mh
                        B[2, ns + j] += v * mh
                        d[ns + j] -= mh * gx
                        for l in range(ns):
                            D[l, ns + j] -= phs[l] * mh
                        for l in range(j, nv):
                            D[ns + j, ns + l] += mh * Hq[l]
        if assemble:  # rows W = [JO_x; JO_y; a_i] of the link's origin live in columns [0, o)
            for q in range(o):
                W[0, q] = JOx[q]
                W[1, q] = JOy[q]
                W[2, q] = AR[i, q]
        # tip of this link: J rows and acceleration, for outputs and the next link
        for q in range(nd):
            JOx[q] -= vt * AR[i, q]
            JOy[q] += Xt * AR[i, q]
        for j in range(nl):
            JOx[o + j] += Lx[j]
            JOy[o + j] += Ly[j]
        if assemble:
            A00 = mt
            A02 = -smv
            A12 = smX
            A22 = sm2
            for q in range(o):
                AW[0, q] = A00 * W[0, q] + A02 * W[2, q]
                AW[1, q] = A00 * W[1, q] + A12 * W[2, q]
                AW[2, q] = A02 * W[0, q] + A12 * W[1, q] + A22 * W[2, q]
            for p in range(o):
                w0, w1, w2_ = W[0, p], W[1, p], W[2, p]
                for q in range(p, o):
                    val = w0 * AW[0, q] + w1 * AW[1, q] + w2_ * AW[2, q]
                    M[p, q] += val
                    if q != p:
                        M[q, p] += val
                for j in range(nl):
                    val = w0 * B[0, j] + w1 * B[1, j] + w2_ * B[2, j]
                    M[p, o + j] += val
                    M[o + j, p] += val
                h[p] += w0 * b0 + w1 * b1 + w2_ * b2
            for j in range(ns):
                for l in range(ns):
                    M[o + j, o + l] += DSS[i, j, l]
            for j in range(nv):
                for l in range(nv):
                    M[o + ns + j, o + ns + l] += DVV[i, j, l]
            for j in range(nl):
                for l in range(j, nl):
                    if D[j, l] != 0.0:
                        M[o + j, o + l] += D[j, l]
                        if l != j:
                            M[o + l, o + j] += D[j, l]
                h[o + j] += d[j]
        tip[i, 0] = alpha
        tip[i, 1] = Xt
        tip[i, 2] = vt
        tip[i, 3] = axt
        tip[i, 4] = ayt
        tip[i, 5] = omega
        for q in range(nd):
            tip[i, 6 + q] = JOx[q]
            tip[i, 6 + nd + q] = JOy[q]
        if i + 1 < N:
            lam = Q[i + 1]
            for j in range(ne):
                lam += SLOPE[i, j] * Q[o + j]
            c = np.cos(lam)
            s = np.sin(lam)
            for q in range(nd):
                jx = JOx[q]
                jy = JOy[q]
                JOx[q] = c * jx + s * jy
                JOy[q] = c * jy - s * jx
            aOx, aOy = c * axt + s * ayt, c * ayt - s * axt


@njit(**_JIT)
def dynamics(f, ic, Q, Qd, M, h):
    """M (nd, nd), h (nd,) in place: M(Q) Q̈ + h(Q, Q̇) = B τ."""
    N = ic[I_N]
    tip = np.empty((N, 6 + 2 * ic[I_ND]))
    _sweep(f, ic, Q, Qd, True, M, h, tip)


@njit(**_JIT)
def _outputs(f, ic, Q, Qd, Qdd, have_qdd, out, tip):
    """Sensor values at (Q, Q̇, Q̈) into out (see output_layout); tip from a tip-only or full sweep."""
    N = ic[I_N]
    nd = ic[I_ND]
    nemax = ic[I_NEMAX]
    SLOPE = _blk(f, ic, F_SLOPE).reshape((N, nemax))
    ROOT = _blk(f, ic, F_ROOT).reshape((N, 3, nemax))
    LEN = _blk(f, ic, F_LEN)
    TR = _blk(f, ic, F_TIPROW)
    Ox = 0.0
    Oy = 0.0
    for i in range(N):
        base = I_LINKS + LINK_INTS * i
        ne, o = ic[base + 3], ic[base + 4]
        s0 = s1 = s2 = s3 = 0.0
        for j in range(ne):
            e = Q[o + j]
            s0 += SLOPE[i, j] * e
            s1 += ROOT[i, 0, j] * e
            s2 += ROOT[i, 1, j] * e
            s3 += ROOT[i, 2, j] * e
        X, v = tip[i, 1], tip[i, 2]
        out[N + i] = X - LEN[i]
        out[2 * N + i] = v
        out[3 * N + i] = s0
        out[4 * N + i] = s1
        out[5 * N + i] = s2
        out[6 * N + i] = s3
        ca = np.cos(tip[i, 0])
        sa = np.sin(tip[i, 0])
        Ox += ca * X - sa * v
        Oy += sa * X + ca * v
    k = 7 * N
    out[k] = Ox
    out[k + 1] = Oy
    ang = 0.0
    for q in range(nd):
        ang += TR[q] * Q[q]
    out[k + 2] = ang
    if have_qdd:
        L = N - 1
        bx = tip[L, 3]
        by = tip[L, 4]
        for q in range(nd):
            bx += tip[L, 6 + q] * Qdd[q]
            by += tip[L, 6 + nd + q] * Qdd[q]
        ca = np.cos(tip[L, 0])
        sa = np.sin(tip[L, 0])
        out[k + 3] = ca * bx - sa * by
        out[k + 4] = sa * bx + ca * by
    else:
        out[k + 3] = np.nan
        out[k + 4] = np.nan


@njit(**_JIT)
def outputs(f, ic, Q, Qd, Qdd, have_qdd, out):
    """Sensor values at (Q, Q̇) (and Q̈ if have_qdd) into out (output_layout); out[:N] untouched."""
    N = ic[I_N]
    nd = ic[I_ND]
    tip = np.empty((N, 6 + 2 * nd))
    M = np.empty((1, 1))
    h = np.empty(1)
    _sweep(f, ic, Q, Qd, False, M, h, tip)
    _outputs(f, ic, Q, Qd, Qdd, have_qdd, out, tip)


@njit(**_JIT)
def _cholesky_solve(S, r, n, L, x):
    """x = −S⁻¹ r for SPD S (n×n) by Cholesky into L; False if S is not positive definite."""
    for j in range(n):
        s = S[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        djj = np.sqrt(s)
        L[j, j] = djj
        for i in range(j + 1, n):
            s = S[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / djj
    for i in range(n):
        s = -r[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return True


@njit(**_JIT)
def _servo_torque(cmd, j, th, thd):
    """Servo τ_j and whether the clamp is active: τ_ff + kp(θ_d − θ) + kd(θ̇_d − θ̇), |τ| ≤ limit_j (0: none)."""
    limit = cmd[C_LIMIT, j]
    tau = cmd[C_TAU_FF, j] + cmd[C_KP, j] * (cmd[C_THETA_D, j] - th) + cmd[C_KD, j] * (cmd[C_THETA_D_DOT, j] - thd)
    if limit > 0.0:
        if tau > limit:
            return limit, True
        if tau < -limit:
            return -limit, True
    return tau, False


@njit(inline="always", **{**_JIT, "cache": False})
def _sat_friction(level, omega_s, thd):
    """τ_f = −level·sat(θ̇/ω_s) N m and its slope −∂τ_f/∂θ̇ at the joint rate thd rad/s (integrators.JointFriction)."""
    s = thd / omega_s
    if s >= 1.0:
        return -level, 0.0
    if s <= -1.0:
        return level, 0.0
    return -level * s, level / omega_s


@njit(**_JIT)
def _friction(cmd, j, thd):
    """Joint j's friction τ_f and its slope from the command's rows (:func:`_sat_friction`)."""
    return _sat_friction(cmd[C_FRICTION, j], cmd[C_OMEGA_S, j], thd)


@njit(**_JIT)
def step(f, ic, Q, Qd, Qdd, a, cmd, mode, out, sensors=True):
    """One generalised-α step in place (see integrators.GeneralizedAlpha.step, the reference).

    cmd (CMD_ROWS, N): rows τ | θ, θ̇, θ̈ (prescribed) | θ_d, θ̇_d, τ_ff, k_p, k_d, |τ| limit (servo; 0: none)
    | the joints' friction level (N m; 0: none) and linear zone ω_s (rad/s), −level·sat(θ̇/ω_s) at the step's
    end, in the implicit solve (integrators.JointFriction; TORQUE and SERVO modes).
    mode: TORQUE, PRESCRIBED or SERVO. out: output_layout (τ of the step,
    sensors, fault info, iterations); sensors False: out's sensor values are left as they were (a loop
    that keeps only its last step's skips their sweep, ~15 % of a step). Returns OK, UNCONVERGED, NONFINITE or DIVERGED; on a fault
    Q, Q̇, Q̈, a are left unchanged.
    """
    N = ic[I_N]
    nd = ic[I_ND]
    scal = _blk(f, ic, F_SCAL)
    h_ = scal[S_H]
    am, af, beta, gamma = scal[S_AM], scal[S_AF], scal[S_BETA], scal[S_GAMMA]
    cq, cv, tol = scal[S_CQ], scal[S_CV], scal[S_TOL]
    SC = _blk(f, ic, F_SCONST).reshape((nd, nd))
    f0 = N if mode == PRESCRIBED else 0
    nf = nd - f0
    k1 = (1.0 - af) / (1.0 - am)
    x = np.empty(nd)
    base_a = np.empty(nd)
    Qp = np.empty(nd)
    Qdp = np.empty(nd)
    Bt = np.zeros(nd)
    for q in range(nd):
        base_a[q] = (af * Qdd[q] - am * a[q]) / (1.0 - am)
        x[q] = Qdd[q]
    fric = False
    if mode == PRESCRIBED:
        for j in range(N):
            x[j] = cmd[C_THETA_DDOT, j]
    else:
        for j in range(N):
            if cmd[C_FRICTION, j] > 0.0:
                fric = True
        if mode == TORQUE:
            for j in range(N):
                Bt[j] = cmd[C_TAU, j]
    for q in range(nd):
        a1 = base_a[q] + k1 * x[q]
        Qp[q] = Q[q] + h_ * Qd[q] + h_ * h_ * (0.5 - beta) * a[q] + h_ * h_ * beta * a1
        Qdp[q] = Qd[q] + h_ * (1.0 - gamma) * a[q] + h_ * gamma * a1
    if mode == PRESCRIBED:
        for j in range(N):
            Qp[j] = cmd[C_THETA, j]
            Qdp[j] = cmd[C_THETA_DOT, j]
    M = np.empty((nd, nd))
    hv = np.empty(nd)
    S = np.empty((nf, nf))
    L = np.empty((nf, nf))
    r = np.empty(nf)
    dx = np.empty(nf)
    tip = np.empty((N, 6 + 2 * nd))
    converged = False
    it = 0
    max_it = ic[I_MAXIT]
    while it < max_it:
        it += 1
        _sweep(f, ic, Qp, Qdp, True, M, hv, tip)
        for p in range(nf):
            for q in range(nf):
                S[p, q] = M[f0 + p, f0 + q] + SC[f0 + p, f0 + q]
        if mode == SERVO:
            for j in range(N):
                tau, sat = _servo_torque(cmd, j, Qp[j], Qdp[j])
                Bt[j] = tau
                if not sat:  # a clamped drive has no stiffness: leave its gains out of the iteration
                    S[j, j] += cq * cmd[C_KP, j] + cv * cmd[C_KD, j]
        if fric:
            for j in range(N):
                if cmd[C_FRICTION, j] > 0.0:
                    tf, slope = _friction(cmd, j, Qdp[j])
                    Bt[j] = (Bt[j] if mode == SERVO else cmd[C_TAU, j]) + tf
                    S[j, j] += cv * slope
        for p in range(nf):
            s = hv[f0 + p] - Bt[f0 + p]
            for q in range(nd):
                s += M[f0 + p, q] * x[q]
            r[p] = s
        if not _cholesky_solve(S, r, nf, L, dx):
            break
        if fric:  # integrators.JointFriction.crossing_scale
            scale = 1.0
            for j in range(N):
                v0 = Qdp[j]
                v1 = v0 + cv * dx[j]
                if cmd[C_FRICTION, j] > 0.0 and abs(v0) >= cmd[C_OMEGA_S, j] and v0 * v1 < 0.0:
                    sj = v0 / (v0 - v1)
                    if sj < scale:
                        scale = sj
            if scale < 1.0:
                for p in range(nf):
                    dx[p] *= scale
        big = 0.0
        qmax = 0.0
        for p in range(nf):
            x[f0 + p] += dx[p]
            Qp[f0 + p] += cq * dx[p]
            Qdp[f0 + p] += cv * dx[p]
            ad = abs(dx[p])
            if not ad <= big:
                big = ad
            aq = abs(Qp[f0 + p])
            if aq > qmax:
                qmax = aq
        step_norm = cq * big
        if not np.isfinite(step_norm):
            break
        if step_norm <= tol * (1.0 + qmax):
            converged = True
            break
    out[out.size - 1] = it
    # divergence check (integrators.divergence_check)
    sq = 0.0
    sqd = 0.0
    for q in range(nd):
        sq += Qp[q]
        sqd += Qdp[q]
    if not (np.isfinite(sq) and np.isfinite(sqd)):
        return NONFINITE
    TD = _blk(f, ic, F_TIPDEF).reshape((N, nd))
    LEN = _blk(f, ic, F_LEN)
    worst = -1.0
    wi = 0
    for i in range(N):
        s = 0.0
        for q in range(nd):
            s += TD[i, q] * Qp[q]
        ratio = abs(s) / LEN[i]
        if ratio > worst:
            worst = ratio
            wi = i
    if worst > scal[S_DIVLIM]:
        out[out.size - 3] = wi
        out[out.size - 2] = worst
        return DIVERGED
    if mode == PRESCRIBED:
        for j in range(N):
            s = hv[j]
            for q in range(nd):
                s += M[j, q] * x[q]
            out[j] = s
    elif mode == SERVO:
        for j in range(N):
            out[j] = _servo_torque(cmd, j, Qp[j], Qdp[j])[0]
    else:
        for j in range(N):
            out[j] = cmd[C_TAU, j]
    if fric:
        for j in range(N):
            if cmd[C_FRICTION, j] > 0.0:
                out[j] += _friction(cmd, j, Qdp[j])[0]
    for q in range(nd):
        Q[q] = Qp[q]
        Qd[q] = Qdp[q]
        a[q] = base_a[q] + k1 * x[q]
        Qdd[q] = x[q]
    if sensors:
        _sweep(f, ic, Q, Qd, False, M, hv, tip)
        _outputs(f, ic, Q, Qd, Qdd, True, out, tip)
    return OK if converged else UNCONVERGED


@njit(**_JIT)
def friction_levels(theta_dot, tau_c, tau_s, v_s, level):
    """level (N,) N m = τ_c + (τ_s − τ_c) exp(−(θ̇/v_s)²) per joint, exactly τ_c where τ_s = τ_c: the breakaway
    law's level at the joint rates theta_dot rad/s (integrators.friction_level calls this too, so that the
    per-step path and :func:`advance` compute it to the same bit)."""
    for j in range(theta_dot.shape[0]):
        level[j] = _breakaway_level(theta_dot[j], tau_c[j], tau_s[j], v_s[j])


@njit(inline="always", **{**_JIT, "cache": False})
def _breakaway_level(theta_dot, tau_c, tau_s, v_s):
    """One joint's friction level τ_c + (τ_s − τ_c) exp(−(θ̇/v_s)²), N m (exactly τ_c where τ_s = τ_c)."""
    x = tau_c
    if tau_s != tau_c:
        r = theta_dot / v_s
        x += (tau_s - tau_c) * np.exp(-r * r)
    return x


@njit(inline="always", **{**_JIT, "cache": False})
def _drive_torque(tau, theta_dot, gain, emf, v_limit):
    """What one joint's drive delivers for the command tau N m at the rate theta_dot rad/s (:func:`advance`'s law:
    a current-mode motor capped by its supply where gain > 0, else tau itself)."""
    if gain > 0.0:  # in the order of drive_torque's numpy, so that the two agree bit for bit
        v = tau / gain + emf * theta_dot
        v = min(max(v, -v_limit), v_limit)
        return gain * (v - emf * theta_dot)
    return tau


@njit(**_JIT)
def advance(f, ic, Q, Qd, Qdd, a, tau, n, out, tau_c, omega_s, tau_s, v_s, gain, emf, v_limit):
    """n torque-driven steps with the joint torques tau (N,) N m commanded, in place; stops at the first fault.

    Each step's torque is what a current-mode drive delivers for tau at the step's start rate θ̇ (the
    supply's ceiling, actuators.Actuators.drive_torque): gain·(clip(τ/gain + emf·θ̇, ±v_limit) − emf·θ̇)
    where gain (N,) N m/V > 0 (a motor), τ itself where gain = 0; emf (N,) V s/rad, v_limit (N,) V (inf:
    none). Each step adds the joints' friction −sat(θ̇/ω_s)·(τ_c + (τ_s − τ_c) exp(−(θ̇/v_s)²)), its level at
    the step's start and its sat(θ̇/ω_s) at the end, in the implicit solve (actuators.Actuators' law: tau_c,
    omega_s, tau_s, v_s (N,); τ_s = τ_c: Coulomb alone; 0: none).
    Returns (status of the last step taken, steps completed, unconverged steps among them): on a fault the
    state is the last valid one, `steps completed` < n and the status says which fault. out holds the
    outputs of the last completed step (output_layout).
    """
    N = ic[I_N]
    cmd = np.zeros((CMD_ROWS, N))
    unconverged = 0
    for j in range(N):
        cmd[C_TAU, j] = tau[j]
        cmd[C_OMEGA_S, j] = omega_s[j]
    level = np.empty(N)
    for k in range(n):
        friction_levels(Qd[:N], tau_c, tau_s, v_s, level)
        for j in range(N):
            cmd[C_FRICTION, j] = level[j]
            cmd[C_TAU, j] = _drive_torque(tau[j], Qd[j], gain[j], emf[j], v_limit[j])
        code = step(f, ic, Q, Qd, Qdd, a, cmd, TORQUE, out, k == n - 1)
        if code == UNCONVERGED:
            unconverged += 1
        elif code != OK:
            if k > 0:  # the last completed step's sensor values, which its step skipped
                outputs(f, ic, Q, Qd, Qdd, True, out)
            return code, k, unconverged
    return OK, n, unconverged


@njit(**_JIT)
def _arms_scratch(ic, B):
    """Floats of :func:`_sweep_arms`' scratch for B arms."""
    nd, nvmax = ic[I_ND], ic[I_NVMAX]
    nl = ic[I_NSMAX] + nvmax
    return B * (8 * nd + 34 + 2 * nvmax + 6 * nl + nl * nl)


@njit(**_JIT)
def _sweep_arms(f, ic, Q, Qd, assemble, M, h, tip, ws, nb):
    """:func:`_sweep_links` for B arms of one model at once, a structure of arrays: Q, Qd (nd, B); M (nd, nd, B);
    h (nd, B); tip (N, 6 + 2 nd, B); ws: :func:`_arms_scratch` floats. Lanes 0 … nb − 1 only (the others are
    left as they were). Every per-arm value is a row over the arms, and every loop over them is innermost
    (they vectorise, with no reordering of an arm's sums: each arm's arithmetic is :func:`_sweep_links`' in
    its order, bit for bit, tested)."""
    B = Q.shape[1]
    N = ic[I_N]
    nd = ic[I_ND]
    nsmax, nvmax = ic[I_NSMAX], ic[I_NVMAX]
    stiff = ic[I_STIFF] != 0
    g, X_, M_, PHS, PHV, HH, DSS, DVV, SLOPE, AR = _link_blocks(f, ic)
    if assemble:
        MR = _blk(f, ic, F_MROT).reshape((nd, nd))
        Kk = _blk(f, ic, F_K).reshape((nd, nd))
        C = _blk(f, ic, F_C).reshape((nd, nd))
        for p in range(nd):
            for q in range(nd):
                v = MR[p, q]
                for b in range(nb):
                    M[p, q, b] = v
        for p in range(nd):
            for b in range(nb):
                h[p, b] = 0.0
            for q in range(nd):
                kq = Kk[p, q]
                cq = C[p, q]
                for b in range(nb):
                    h[p, b] += kq * Q[q, b] + cq * Qd[q, b]
    nlmax = nsmax + nvmax
    o_ = 0
    JOx, o_ = ws[o_:o_ + nd * B].reshape((nd, B)), o_ + nd * B
    JOy, o_ = ws[o_:o_ + nd * B].reshape((nd, B)), o_ + nd * B
    W, o_ = ws[o_:o_ + 3 * nd * B].reshape((3, nd, B)), o_ + 3 * nd * B
    AW, o_ = ws[o_:o_ + 3 * nd * B].reshape((3, nd, B)), o_ + 3 * nd * B
    Hq, o_ = ws[o_:o_ + nvmax * B].reshape((nvmax, B)), o_ + nvmax * B
    Hqd, o_ = ws[o_:o_ + nvmax * B].reshape((nvmax, B)), o_ + nvmax * B
    Bm, o_ = ws[o_:o_ + 3 * nlmax * B].reshape((3, nlmax, B)), o_ + 3 * nlmax * B
    D, o_ = ws[o_:o_ + nlmax * nlmax * B].reshape((nlmax, nlmax, B)), o_ + nlmax * nlmax * B
    d, o_ = ws[o_:o_ + nlmax * B].reshape((nlmax, B)), o_ + nlmax * B
    Lx, o_ = ws[o_:o_ + nlmax * B].reshape((nlmax, B)), o_ + nlmax * B
    Ly, o_ = ws[o_:o_ + nlmax * B].reshape((nlmax, B)), o_ + nlmax * B
    T = ws[o_:o_ + 34 * B].reshape((34, B))
    (alpha, omega, w2, sa, ca, mt, smv, smX, sm2, b0, b1, b2, Xt, vt, axt, ayt, us, usd, v, vd, X, Xd, qdHqd,
     qHq, qHqd, ax, ay, gx, gy, lam_, c_, s_, aOx, aOy) = (T[0], T[1], T[2], T[3], T[4], T[5], T[6], T[7], T[8],
        T[9], T[10], T[11], T[12], T[13], T[14], T[15], T[16], T[17], T[18], T[19], T[20], T[21], T[22], T[23],
        T[24], T[25], T[26], T[27], T[28], T[29], T[30], T[31], T[32], T[33])
    JOx[:, :nb] = 0.0
    JOy[:, :nb] = 0.0
    aOx[:nb] = 0.0
    aOy[:nb] = 0.0
    for i in range(N):
        base = I_LINKS + LINK_INTS * i
        P, ns, nv, ne, o = ic[base], ic[base + 1], ic[base + 2], ic[base + 3], ic[base + 4]
        nl = ns + nv
        for b in range(nb):
            alpha[b] = 0.0
            omega[b] = 0.0
        for q in range(nd):
            ar = AR[i, q]
            for b in range(nb):
                alpha[b] += ar * Q[q, b]
                omega[b] += ar * Qd[q, b]
        for b in range(nb):
            w2[b] = omega[b] * omega[b]
            sa[b] = np.sin(alpha[b])
            ca[b] = np.cos(alpha[b])
            mt[b] = smv[b] = smX[b] = sm2[b] = 0.0
            b0[b] = b1[b] = b2[b] = 0.0
            Xt[b] = vt[b] = axt[b] = ayt[b] = 0.0
        Bm[:, :nl, :nb] = 0.0
        d[:nl, :nb] = 0.0
        D[:nl, :nl, :nb] = 0.0
        k0 = 0 if assemble else P - 1
        for k in range(k0, P):
            m = M_[i, k]
            for b in range(nb):
                us[b] = usd[b] = v[b] = vd[b] = 0.0
            for j in range(ns):
                ph = PHS[i, k, j]
                for b in range(nb):
                    us[b] += ph * Q[o + j, b]
                    usd[b] += ph * Qd[o + j, b]
            for j in range(nv):
                ph = PHV[i, k, j]
                for b in range(nb):
                    v[b] += ph * Q[o + ns + j, b]
                    vd[b] += ph * Qd[o + ns + j, b]
            xk = X_[i, k]
            for b in range(nb):
                X[b] = xk + us[b]
                Xd[b] = usd[b]
                qdHqd[b] = 0.0
            if stiff:
                for b in range(nb):
                    qHq[b] = 0.0
                    qHqd[b] = 0.0
                for j in range(nv):
                    for b in range(nb):
                        Hq[j, b] = 0.0
                        Hqd[j, b] = 0.0
                    for l in range(nv):
                        hjl = HH[i, k, j, l]
                        for b in range(nb):
                            Hq[j, b] += hjl * Q[o + ns + l, b]
                            Hqd[j, b] += hjl * Qd[o + ns + l, b]
                    for b in range(nb):
                        qv = Q[o + ns + j, b]
                        qHq[b] += qv * Hq[j, b]
                        qHqd[b] += qv * Hqd[j, b]
                        qdHqd[b] += Qd[o + ns + j, b] * Hqd[j, b]
                for b in range(nb):
                    X[b] -= 0.5 * qHq[b]
                    Xd[b] -= qHqd[b]
            for b in range(nb):
                ax[b] = aOx[b] - w2[b] * X[b] - 2.0 * omega[b] * vd[b] - qdHqd[b]
                ay[b] = aOy[b] - w2[b] * v[b] + 2.0 * omega[b] * Xd[b]
            if k == P - 1:
                for b in range(nb):
                    Xt[b], vt[b], axt[b], ayt[b] = X[b], v[b], ax[b], ay[b]
                for j in range(ns):
                    for b in range(nb):
                        Lx[j, b] = PHS[i, k, j]
                        Ly[j, b] = 0.0
                for j in range(nv):
                    for b in range(nb):
                        Lx[ns + j, b] = -Hq[j, b] if stiff else 0.0
                        Ly[ns + j, b] = PHV[i, k, j]
            if assemble:
                for b in range(nb):
                    gx[b] = ax[b]
                    gy[b] = ay[b]
                    if g != 0.0:
                        gx[b] += g * sa[b]
                        gy[b] += g * ca[b]
                    mt[b] += m
                    smv[b] += m * v[b]
                    smX[b] += m * X[b]
                    sm2[b] += m * (v[b] * v[b] + X[b] * X[b])
                    b0[b] += m * gx[b]
                    b1[b] += m * gy[b]
                    b2[b] += m * (X[b] * gy[b] - v[b] * gx[b])
                for j in range(ns):
                    ph = m * PHS[i, k, j]
                    for b in range(nb):
                        Bm[0, j, b] += ph
                        Bm[2, j, b] -= v[b] * ph
                        d[j, b] += ph * gx[b]
                for j in range(nv):
                    pv = m * PHV[i, k, j]
                    for b in range(nb):
                        Bm[1, ns + j, b] += pv
                        Bm[2, ns + j, b] += X[b] * pv
                        d[ns + j, b] += pv * gy[b]
                if stiff:
                    for j in range(nv):
                        for b in range(nb):
                            mh = m * Hq[j, b]
                            Bm[0, ns + j, b] -= mh
                            Bm[2, ns + j, b] += v[b] * mh
                            d[ns + j, b] -= mh * gx[b]
                        for l in range(ns):
                            pl = PHS[i, k, l]
                            for b in range(nb):
                                D[l, ns + j, b] -= pl * (m * Hq[j, b])
                        for l in range(j, nv):
                            for b in range(nb):
                                D[ns + j, ns + l, b] += (m * Hq[j, b]) * Hq[l, b]
        if assemble:
            for q in range(o):
                ar = AR[i, q]
                for b in range(nb):
                    W[0, q, b] = JOx[q, b]
                    W[1, q, b] = JOy[q, b]
                    W[2, q, b] = ar
        for q in range(nd):
            ar = AR[i, q]
            for b in range(nb):
                JOx[q, b] -= vt[b] * ar
                JOy[q, b] += Xt[b] * ar
        for j in range(nl):
            for b in range(nb):
                JOx[o + j, b] += Lx[j, b]
                JOy[o + j, b] += Ly[j, b]
        if assemble:
            for q in range(o):
                for b in range(nb):
                    AW[0, q, b] = mt[b] * W[0, q, b] + (-smv[b]) * W[2, q, b]
                    AW[1, q, b] = mt[b] * W[1, q, b] + smX[b] * W[2, q, b]
                    AW[2, q, b] = (-smv[b]) * W[0, q, b] + smX[b] * W[1, q, b] + sm2[b] * W[2, q, b]
            for p in range(o):
                for q in range(p, o):
                    for b in range(nb):
                        val = W[0, p, b] * AW[0, q, b] + W[1, p, b] * AW[1, q, b] + W[2, p, b] * AW[2, q, b]
                        M[p, q, b] += val
                        if q != p:
                            M[q, p, b] += val
                for j in range(nl):
                    for b in range(nb):
                        val = W[0, p, b] * Bm[0, j, b] + W[1, p, b] * Bm[1, j, b] + W[2, p, b] * Bm[2, j, b]
                        M[p, o + j, b] += val
                        M[o + j, p, b] += val
                for b in range(nb):
                    h[p, b] += W[0, p, b] * b0[b] + W[1, p, b] * b1[b] + W[2, p, b] * b2[b]
            for j in range(ns):
                for l in range(ns):
                    dv = DSS[i, j, l]
                    for b in range(nb):
                        M[o + j, o + l, b] += dv
            for j in range(nv):
                for l in range(nv):
                    dv = DVV[i, j, l]
                    for b in range(nb):
                        M[o + ns + j, o + ns + l, b] += dv
            for j in range(nl):
                for l in range(j, nl):
                    for b in range(nb):
                        if D[j, l, b] != 0.0:
                            M[o + j, o + l, b] += D[j, l, b]
                            if l != j:
                                M[o + l, o + j, b] += D[j, l, b]
                for b in range(nb):
                    h[o + j, b] += d[j, b]
        for b in range(nb):
            tip[i, 0, b], tip[i, 1, b], tip[i, 2, b] = alpha[b], Xt[b], vt[b]
            tip[i, 3, b], tip[i, 4, b], tip[i, 5, b] = axt[b], ayt[b], omega[b]
        for q in range(nd):
            for b in range(nb):
                tip[i, 6 + q, b] = JOx[q, b]
                tip[i, 6 + nd + q, b] = JOy[q, b]
        if i + 1 < N:
            for b in range(nb):
                lam_[b] = Q[i + 1, b]
            for j in range(ne):
                sl = SLOPE[i, j]
                for b in range(nb):
                    lam_[b] += sl * Q[o + j, b]
            for b in range(nb):
                c_[b] = np.cos(lam_[b])
                s_[b] = np.sin(lam_[b])
            for q in range(nd):
                for b in range(nb):
                    jx = JOx[q, b]
                    jy = JOy[q, b]
                    JOx[q, b] = c_[b] * jx + s_[b] * jy
                    JOy[q, b] = c_[b] * jy - s_[b] * jx
            for b in range(nb):
                ax0 = c_[b] * axt[b] + s_[b] * ayt[b]
                aOy[b] = c_[b] * ayt[b] - s_[b] * axt[b]
                aOx[b] = ax0


@njit(**_JIT)
def _swap_lanes(s, t, planes, flags, lane):
    """Exchange lanes s and t of every per-arm array: the rows of planes (k, rows, B) and flags (k, B), lane (B,)."""
    for c in range(planes.shape[0]):
        for r in range(planes.shape[1]):
            planes[c, r, s], planes[c, r, t] = planes[c, r, t], planes[c, r, s]
    for c in range(flags.shape[0]):
        flags[c, s], flags[c, t] = flags[c, t], flags[c, s]
    lane[s], lane[t] = lane[t], lane[s]


@njit(**_JIT)
def _front(keep, n, planes, flags, lane):
    """Bring the lanes i < n whose flags[keep, i] is set ahead of the others (:func:`_swap_lanes`); returns how many
    they are."""
    i, j = 0, n - 1
    while True:
        while i <= j and flags[keep, i] != 0:
            i += 1
        while j > i and flags[keep, j] == 0:
            j -= 1
        if i >= j:
            return i
        _swap_lanes(i, j, planes, flags, lane)


# the rows of _advance_arms' per-arm arrays: planes (state and iterate, (nd, B) each; the drive's torque and the
# friction level, N rows of nd) and flags (B,)
P_Q, P_QD, P_QDD, P_A, P_X, P_BASE, P_QP, P_QDP, P_TAU, P_LEVEL = range(10)
G_ACTIVE, G_GOING, G_CONV, G_FRIC, G_ITS = range(5)


@njit(**_JIT)
def _advance_arms(f, ic, Q, Qd, Qdd, a, tau, n, out, tau_c, omega_s, tau_s, v_s, gain, emf, v_limit, status, done,
                  unconverged):
    """:func:`advance_many` for B arms in lanes (a structure of arrays, the loops over the arms innermost):
    each arm's steps are :func:`advance`'s, arithmetic and order, so its state, outputs, status, steps done and
    unconverged count are the serial ones bit for bit (tested, faults and friction included). An arm that
    faults stops there; the others go on. The loops run over lanes 0 … ng − 1: once half of them or more have
    stopped iterating, the arms still iterating are brought ahead (their lanes exchanged; `lane` says whose is
    where), so that the few arms that need more Newton iterations than the others do not cost every lane's."""
    B = Q.shape[0]
    N = ic[I_N]
    nd = ic[I_ND]
    scal = _blk(f, ic, F_SCAL)
    h_ = scal[S_H]
    am, af, beta, gamma = scal[S_AM], scal[S_AF], scal[S_BETA], scal[S_GAMMA]
    cq, cv, tol = scal[S_CQ], scal[S_CV], scal[S_TOL]
    SC = _blk(f, ic, F_SCONST).reshape((nd, nd))
    TD = _blk(f, ic, F_TIPDEF).reshape((N, nd))
    LEN = _blk(f, ic, F_LEN)
    max_it = ic[I_MAXIT]
    k1 = (1.0 - af) / (1.0 - am)
    size = out.shape[1]
    # structure of arrays: coordinate-major, the arms innermost (the loops over them vectorise)
    planes = np.empty((10, nd, B))
    Qt, Qdt, Qddt, at = planes[P_Q], planes[P_QD], planes[P_QDD], planes[P_A]
    x, base_a, Qp, Qdp = planes[P_X], planes[P_BASE], planes[P_QP], planes[P_QDP]
    tcmd, level = planes[P_TAU], planes[P_LEVEL]  # rows 0 … N − 1 used
    flags = np.zeros((5, B), dtype=np.int64)
    active, going, conv, fric, its = flags[G_ACTIVE], flags[G_GOING], flags[G_CONV], flags[G_FRIC], flags[G_ITS]
    lane = np.arange(B)  # the arm lane[b] in lane b
    for b in range(B):
        for q in range(nd):
            Qt[q, b], Qdt[q, b], Qddt[q, b], at[q, b] = Q[b, q], Qd[b, q], Qdd[b, q], a[b, q]
        active[b] = 1
    M, hv, tip = np.empty((nd, nd, B)), np.empty((nd, B)), np.empty((N, 6 + 2 * nd, B))
    S, L, r, dx = np.empty((nd, nd, B)), np.empty((nd, nd, B)), np.empty((nd, B)), np.empty((nd, B))
    Bt = np.zeros((nd, B))
    acc = np.empty(B)
    ws = np.empty(_arms_scratch(ic, B))
    for b in range(B):
        status[b] = OK
        done[b] = n
        unconverged[b] = 0
    n_active = B  # lanes 0 … n_active − 1 hold the arms that have not faulted
    for k in range(n):
        if n_active == 0:
            break
        na = n_active
        # the drive's torque and the friction level at the step's start rate (advance's order)
        for j in range(N):
            for b in range(na):
                level[j, b] = _breakaway_level(Qdt[j, b], tau_c[j], tau_s[j], v_s[j])
                tcmd[j, b] = _drive_torque(tau[lane[b], j], Qdt[j, b], gain[j], emf[j], v_limit[j])
        for b in range(na):
            fric[b] = 0
            for j in range(N):
                if level[j, b] > 0.0:
                    fric[b] = 1
        for q in range(nd):
            for b in range(na):
                base_a[q, b] = (af * Qddt[q, b] - am * at[q, b]) / (1.0 - am)
                x[q, b] = Qddt[q, b]
        for q in range(nd):
            for b in range(na):
                a1 = base_a[q, b] + k1 * x[q, b]
                Qp[q, b] = Qt[q, b] + h_ * Qdt[q, b] + h_ * h_ * (0.5 - beta) * at[q, b] + h_ * h_ * beta * a1
                Qdp[q, b] = Qdt[q, b] + h_ * (1.0 - gamma) * at[q, b] + h_ * gamma * a1
        for b in range(na):
            going[b] = 1
            conv[b] = 0
            its[b] = 0
        ng = na  # lanes 0 … ng − 1 are still iterating
        it = 0
        while it < max_it and ng > 0:
            it += 1
            for b in range(ng):
                if going[b] != 0:
                    its[b] = it  # the serial step counts the iteration it stops at (a failed Cholesky's too)
            _sweep_arms(f, ic, Qp, Qdp, True, M, hv, tip, ws, ng)
            for p in range(nd):
                for q in range(nd):
                    sc = SC[p, q]
                    for b in range(ng):
                        S[p, q, b] = M[p, q, b] + sc
            for j in range(N):
                for b in range(ng):
                    Bt[j, b] = tcmd[j, b]
                    lv = level[j, b]
                    if fric[b] != 0 and lv > 0.0:
                        tf, sl = _sat_friction(lv, omega_s[j], Qdp[j, b])
                        Bt[j, b] = tcmd[j, b] + tf
                        S[j, j, b] += cv * sl
            for p in range(nd):
                for b in range(ng):
                    r[p, b] = hv[p, b] - Bt[p, b]
                for q in range(nd):
                    for b in range(ng):
                        r[p, b] += M[p, q, b] * x[q, b]
            # Cholesky, the arms in lanes (each arm's sums in the serial order); an arm whose S is not positive
            # definite stops (unconverged), as the serial step's break
            for jj in range(nd):
                for b in range(ng):
                    acc[b] = S[jj, jj, b]
                for kk in range(jj):
                    for b in range(ng):
                        acc[b] -= L[jj, kk, b] * L[jj, kk, b]
                for b in range(ng):
                    s_ = acc[b]
                    if not s_ > 0.0:
                        going[b] = 0
                        s_ = 1.0
                    L[jj, jj, b] = np.sqrt(s_)
                for i2 in range(jj + 1, nd):
                    for b in range(ng):
                        acc[b] = S[i2, jj, b]
                    for kk in range(jj):
                        for b in range(ng):
                            acc[b] -= L[i2, kk, b] * L[jj, kk, b]
                    for b in range(ng):
                        L[i2, jj, b] = acc[b] / L[jj, jj, b]
            for i2 in range(nd):
                for b in range(ng):
                    acc[b] = -r[i2, b]
                for kk in range(i2):
                    for b in range(ng):
                        acc[b] -= L[i2, kk, b] * dx[kk, b]
                for b in range(ng):
                    dx[i2, b] = acc[b] / L[i2, i2, b]
            for i2 in range(nd - 1, -1, -1):
                for b in range(ng):
                    acc[b] = dx[i2, b]
                for kk in range(i2 + 1, nd):
                    for b in range(ng):
                        acc[b] -= L[kk, i2, b] * dx[kk, b]
                for b in range(ng):
                    dx[i2, b] = acc[b] / L[i2, i2, b]
            n_go = 0
            for b in range(ng):
                if going[b] == 0:
                    continue
                if fric[b] != 0:
                    sc_ = 1.0
                    for j in range(N):
                        v0 = Qdp[j, b]
                        v1 = v0 + cv * dx[j, b]
                        if level[j, b] > 0.0 and abs(v0) >= omega_s[j] and v0 * v1 < 0.0:
                            sj = v0 / (v0 - v1)
                            if sj < sc_:
                                sc_ = sj
                    if sc_ < 1.0:
                        for p in range(nd):
                            dx[p, b] *= sc_
                bg = 0.0
                qm = 0.0
                for p in range(nd):
                    x[p, b] += dx[p, b]
                    Qp[p, b] += cq * dx[p, b]
                    Qdp[p, b] += cv * dx[p, b]
                    ad = abs(dx[p, b])
                    if not ad <= bg:
                        bg = ad
                    aq = abs(Qp[p, b])
                    if aq > qm:
                        qm = aq
                step_norm = cq * bg
                if not np.isfinite(step_norm):
                    going[b] = 0
                elif step_norm <= tol * (1.0 + qm):
                    conv[b] = 1
                    going[b] = 0
                else:
                    n_go += 1
            if 2 * n_go <= ng:  # half the lanes or fewer still iterate: bring those ahead (a few exchanges)
                ng = _front(G_GOING, ng, planes, flags, lane)
        for b in range(na):
            arm = lane[b]
            out[arm, size - 1] = its[b]
            s1 = 0.0
            s2 = 0.0
            for q in range(nd):
                s1 += Qp[q, b]
                s2 += Qdp[q, b]
            code = OK
            if not (np.isfinite(s1) and np.isfinite(s2)):
                code = NONFINITE
            else:
                worst = -1.0
                wi = 0
                for i in range(N):
                    s_ = 0.0
                    for q in range(nd):
                        s_ += TD[i, q] * Qp[q, b]
                    ratio = abs(s_) / LEN[i]
                    if ratio > worst:
                        worst = ratio
                        wi = i
                if worst > scal[S_DIVLIM]:
                    out[arm, size - 3] = wi
                    out[arm, size - 2] = worst
                    code = DIVERGED
            if code != OK:
                status[arm] = code
                done[arm] = k
                active[b] = 0
                n_active -= 1
                continue
            for j in range(N):
                t = tcmd[j, b]
                lv = level[j, b]
                if fric[b] != 0 and lv > 0.0:
                    t += _sat_friction(lv, omega_s[j], Qdp[j, b])[0]
                out[arm, j] = t
            for q in range(nd):
                Qt[q, b] = Qp[q, b]
                Qdt[q, b] = Qdp[q, b]
                at[q, b] = base_a[q, b] + k1 * x[q, b]
                Qddt[q, b] = x[q, b]
            if conv[b] == 0:
                unconverged[arm] += 1
        if n_active < na:
            _front(G_ACTIVE, na, planes, flags, lane)
    # outputs of each arm's last valid state (a tip-only sweep of all, kept where a step was completed)
    _sweep_arms(f, ic, Qt, Qdt, False, M, hv, tip, ws, B)
    tb = np.empty((N, 6 + 2 * nd))
    ob = np.empty(size)
    for b in range(B):
        arm = lane[b]
        for q in range(nd):
            Q[arm, q], Qd[arm, q], Qdd[arm, q], a[arm, q] = Qt[q, b], Qdt[q, b], Qddt[q, b], at[q, b]
        if done[arm] > 0:
            for i in range(N):
                for c in range(6 + 2 * nd):
                    tb[i, c] = tip[i, c, b]
            for c in range(size):
                ob[c] = out[arm, c]
            _outputs(f, ic, Q[arm], Qd[arm], Qdd[arm], True, ob, tb)
            for c in range(N, size - 3):
                out[arm, c] = ob[c]


#: arms a batched call takes in lanes (_advance_arms) from this many on; fewer go one by one (advance): the lanes'
#: fixed cost per step is that of ~10 arms (bench/bench_kernel.py --arms)
LANES_FROM = 16


@njit(**_JIT)
def advance_many(f, ic, Q, Qd, Qdd, a, tau, n, out, tau_c, omega_s, tau_s, v_s, gain, emf, v_limit, status, done,
                 unconverged):
    """:func:`advance` for B arms of one model in one call: Q, Qd, Qdd, a (B, n_dof), tau (B, N),
    out (B, output size), tau_c, omega_s, tau_s, v_s, gain, emf, v_limit (N,); per arm status, done (steps
    completed), unconverged (B,). From LANES_FROM arms on, all in lanes (:func:`_advance_arms`), else one by
    one; the same result bit for bit either way."""
    if Q.shape[0] >= LANES_FROM:
        _advance_arms(f, ic, Q, Qd, Qdd, a, tau, n, out, tau_c, omega_s, tau_s, v_s, gain, emf, v_limit, status,
                      done, unconverged)
        return
    for b in range(Q.shape[0]):
        c, k, u = advance(f, ic, Q[b], Qd[b], Qdd[b], a[b], tau[b], n, out[b], tau_c, omega_s, tau_s, v_s, gain,
                          emf, v_limit)
        status[b] = c
        done[b] = k
        unconverged[b] = u


#: the worker threads of advance_many_threads per process id: (pool, its workers), made at the first call that
#: needs them. A forked child has none of its parent's threads (the parent's pool would never run its work), so
#: it finds no pool under its own id and makes one.
_POOLS: dict[int, tuple[ThreadPoolExecutor, int]] = {}
_POOL_LOCK = threading.Lock()


def _pool(workers: int) -> ThreadPoolExecutor:
    """This process's pool of at least `workers` threads (a larger one replaces a smaller)."""
    with _POOL_LOCK:
        pool, have = _POOLS.get(os.getpid(), (None, 0))
        if have < workers:
            have = max(workers, thread_count() - 1)
            pool = ThreadPoolExecutor(max_workers=have, thread_name_prefix="flexarm_arms")
            _POOLS[os.getpid()] = pool, have
        return pool


def advance_many_threads(f, ic, Q, Qd, Qdd, a, tau, n, out, tau_c, omega_s, tau_s, v_s, gain, emf, v_limit, status,
                         done, unconverged, blocks):
    """:func:`advance_many` with the arms split into `blocks` blocks run at once, one block a thread: this
    thread takes the first, a pool of Python threads the rest, each block one compiled call that releases the
    GIL (nogil), as EnvPool's thread pool does. Each arm's steps are :func:`advance`'s, so the result is the
    serial one bit for bit whatever the number of threads or blocks.

    A pool rather than numba's parallel loop (``prange``): compiling that loop took ~100 s of a fresh install's
    ~240 s, for no gain on the blocks' own arithmetic, and numba's default threading layer (workqueue) aborts
    the process when two threads enter a parallel loop at once."""
    B = Q.shape[0]
    T = max(1, min(int(blocks), B))

    def block(c):  # rows of a C array: C arrays again, so advance_many's one compiled signature serves every block
        r = slice(c * B // T, (c + 1) * B // T)
        advance_many(f, ic, Q[r], Qd[r], Qdd[r], a[r], tau[r], n, out[r], tau_c, omega_s, tau_s, v_s, gain, emf,
                     v_limit, status[r], done[r], unconverged[r])

    if T == 1:
        block(0)
        return
    pool = _pool(T - 1)
    rest = [pool.submit(block, c) for c in range(1, T)]
    block(0)
    for r in rest:
        r.result()


def thread_count() -> int:
    """The threads the batched calls may use: numba's count (NUMBA_NUM_THREADS, every core by default); 1 without
    numba (the blocks would hold the GIL)."""
    return int(numba.config.NUMBA_NUM_THREADS) if AVAILABLE else 1


@njit(**_JIT)
def run(f, ic, Q, Qd, Qdd, a, cmds, mode, every, keep_Q, keep_Qd, keep_out, out):
    """The loop over steps inside the compiled code: len(cmds) steps of one mode, in place.

    cmds (n, 10, N): each step's command (:func:`step`'s rows; for PRESCRIBED θ, θ̇, θ̈ at the step's
    end). Every `every`-th step's Q, Q̇ (rad, m; rad/s, m/s) and outputs (output_layout) go to row
    k // every − 1 of keep_Q, keep_Qd (n // every, n_dof) and keep_out (n // every, size); out (size,)
    holds the last step's outputs (on a fault its fault_link, fault_ratio). Returns (status of the last
    step taken, steps completed, unconverged steps): on a fault the state is the last valid one and
    the rows past the steps completed are left as they were.
    """
    unconverged = 0
    n = cmds.shape[0]
    for k in range(n):
        code = step(f, ic, Q, Qd, Qdd, a, cmds[k], mode, out, (k + 1) % every == 0 or k == n - 1)
        if code == UNCONVERGED:
            unconverged += 1
        elif code != OK:
            if k > 0 and k % every != 0:  # the last completed step's sensor values, which its step skipped
                outputs(f, ic, Q, Qd, Qdd, True, out)
            return code, k, unconverged
        if (k + 1) % every == 0:
            r = (k + 1) // every - 1
            for q in range(Q.size):
                keep_Q[r, q] = Q[q]
                keep_Qd[r, q] = Qd[q]
            for j in range(out.size):
                keep_out[r, j] = out[j]
    return OK, cmds.shape[0], unconverged


# ---------------------------------------------------------------- the on-disk cache
#: what the sim node steps with (the model's dynamics, Simulator.update, hold, outputs): its first start compiles these
SIM_FUNCTIONS = ("dynamics", "step", "advance", "outputs", "friction_levels")


def cache_is_warm(names=None) -> bool:
    """True when every kernel function (or those named) has an entry in numba's on-disk cache (a start then
    takes ~1 s, not the ~30–120 s of compiling). Reads numba's cache index files; False without numba."""
    if not AVAILABLE:
        return False
    from pathlib import Path

    dispatchers = [v for k, v in globals().items() if hasattr(getattr(v, "_cache", None), "_cache_file")
                   and (names is None or k in names)]
    try:  # an index whose source stamp no longer matches kernel.py loads as empty: that is cold too
        return bool(dispatchers) and all(Path(d._cache._cache_file._index_path).is_file()
                                         and d._cache._cache_file._load_index() for d in dispatchers)
    except (AttributeError, OSError, EOFError, ValueError):  # another numba's internals: say cold, the caller only logs more
        return False
