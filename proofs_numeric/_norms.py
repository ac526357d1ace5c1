"""Discrete H¹ norms and the sup of norm ratios under the backstepping transforms.

States live on x_i = i/N (nodal values).  On that grid

    ‖f‖² = Σ trapezoid weights · f_i²,   ‖f_x‖² = h Σ ((f_{i+1} - f_i)/h)²,

    Ψ_full(w) = ‖w‖² + ‖w_x‖²                   (eq:def_psi, full-kernel)
    Ψ_gain(w) = w(0)² + ‖w‖² + ‖w_x‖²           (eq:new_psi_def, gain-only)
    Ω(u)      = u(0)² + ‖u‖² + ‖u_x‖²           (eq:u_norm_def, eq:omega_def_pbc)

and the transforms are matrices: w = (I - K)u with K the trapezoid convolution by the
kernel at the fixed ν (eq:w_true_k_1 / eq:w_def), u = (I - K)⁻¹ w (its exact discrete
inverse, i.e. u = w + l∗w, eq:lhat_ppty).  For a fixed ν the largest ratio over all
states is the top generalized eigenvalue of (Aᵀ Q_num A, Q_den); its eigenvector is an
actual state (scaled so that w(0) = ν when its w(0) ≠ 0), so the sup over states with
w(0) = ν is attained up to that scaling.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


def conv_matrix(k: np.ndarray, h: float) -> np.ndarray:
    """Matrix of f ↦ (k∗f)(x_i) = h[½k_i f_0 + Σ_{0<j<i} k_{i-j} f_j + ½k_0 f_i] (trapezoid)."""
    n1 = k.size
    idx = np.subtract.outer(np.arange(n1), np.arange(n1))
    T = np.where(idx >= 0, k[np.clip(idx, 0, None)], 0.0) * h
    T[:, 0] *= 0.5
    T[np.arange(n1), np.arange(n1)] *= 0.5
    T[0, 0] = 0.0
    return T


def forms(n1: int, h: float):
    """Quadratic-form matrices: e0 (f(0)²), mass (‖f‖²), stiff (‖f_x‖²)."""
    w = np.full(n1, h)
    w[0] = w[-1] = h / 2
    mass = np.diag(w)
    D = (np.eye(n1, k=1) - np.eye(n1))[:-1] / h
    stiff = h * D.T @ D
    e0 = np.zeros((n1, n1))
    e0[0, 0] = 1.0
    return e0, mass, stiff


def top_ratio(A: np.ndarray, Qnum: np.ndarray, Qden: np.ndarray):
    """max_v (Av)ᵀQnum(Av) / vᵀQden v and the maximising v."""
    a = A.T @ Qnum @ A
    a = 0.5 * (a + a.T)
    n = a.shape[0]
    vals, vecs = sla.eigh(a, Qden, subset_by_index=[n - 1, n - 1])
    return float(vals[-1]), vecs[:, -1]


def ratios(k: np.ndarray, h: float, *, gain_only: bool):
    """(sup Ψ(w)/Ω(u), sup Ω(u)/Ψ(w), worst states) for the kernel samples ``k`` at one ν.

    Full-kernel: w(1) = 0 is imposed in the second ratio (the target system's boundary
    condition, which the proof uses through w(0)² ≤ Ψ(w), eq:u2_0_bound)."""
    n1 = k.size
    e0, mass, stiff = forms(n1, h)
    I = np.eye(n1)
    K = conv_matrix(k, h)
    W = I - K                      # u ↦ w
    U = np.linalg.solve(W, I)      # w ↦ u
    Omega = e0 + mass + stiff
    Psi = (e0 if gain_only else 0.0) + mass + stiff
    delta_ratio, u_star = top_ratio(W, Psi, Omega)
    if gain_only:
        rho_ratio, w_star = top_ratio(U, Omega, Psi)
    else:  # restrict to w with w(1) = 0
        P = I[:, :-1]
        r, v = top_ratio(U @ P, Omega, P.T @ Psi @ P)
        rho_ratio, w_star = r, P @ v
    return delta_ratio, rho_ratio, u_star, w_star


def state_ratios(k: np.ndarray, h: float, states: np.ndarray, *, gain_only: bool):
    """Ψ(w)/Ω(u) for u in ``states`` and Ω(u)/Ψ(w) for w in ``states`` (rows)."""
    n1 = k.size
    e0, mass, stiff = forms(n1, h)
    K = conv_matrix(k, h)
    W = np.eye(n1) - K
    Omega = e0 + mass + stiff
    Psi = (e0 if gain_only else 0.0) + mass + stiff

    def q(Q, v):
        return np.einsum("ri,ij,rj->r", v, Q, v)

    w_of_u = states @ W.T
    u_of_w = np.linalg.solve(W, states.T).T
    return q(Psi, w_of_u) / q(Omega, states), q(Omega, u_of_w) / q(Psi, states)
