"""The material laws across samples, fitted to the per-sample estimates of a fit (SI units).

Weighted by the estimates' standard deviations (samples without one are left out):

* G: ``G0`` and ``q`` of eq. 2 with nu = 0.5, G = G0 (1 + 2.8333 phi + 2.5 q phi^2),
  phi = phi_MH + phi_MS (linear least squares in G0 and G0 q);
* Mr: the linear law Mr = Mr0 + dMr/dphi_MS phi_MS (linear least squares);
* chi0: ``mu_e`` of eq. 24 (Lichtenecker), chi0 = chi_MH + mu_e^(phi_MS / (1 - phi_MH)) - 1
  with chi_MH = 0.03 (Gauss-Newton on ln mu_e).

Each law comes with its standard deviations, reduced chi^2 and the paper's values.
"""
from __future__ import annotations

import math

import numpy as np

from maepetsc.model import materials


def _wlsq(A, y, s):
    """Weighted linear least squares: (coef, cov, chi2_red) with weights 1/s^2; cov from the
    weights (external), chi2_red = chi^2 / (n - p) (None if n == p)."""
    w = 1.0 / np.asarray(s, float)
    Aw, yw = A * w[:, None], y * w
    coef, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
    cov = np.linalg.inv(Aw.T @ Aw)
    r = yw - Aw @ coef
    dof = len(y) - A.shape[1]
    return coef, cov, (float(r @ r) / dof if dof > 0 else None)


def fit_laws(records: list) -> dict:
    """G0 and q of eq. 2, Mr = Mr0 + dMr/dphi_MS phi_MS, mu_e of eq. 24 from the per-sample
    estimates, weighted by their standard deviations (samples without one are left out)."""
    out = {}
    nu = 0.5
    c1 = (16 - 15 * nu) / (2 * (4 - 5 * nu))
    c2q = 15 * (1 - nu) / (2 * (4 - 5 * nu))          # c2 = q * c2q
    g = [r for r in records if r.get("G_Pa_std")]
    if len(g) >= 2:
        phi = np.array([r["phi_MH"] + r["phi_MS"] for r in g])
        y = np.array([r["G_Pa"] for r in g])
        s = np.array([r["G_Pa_std"] for r in g])
        A = np.stack([1 + c1 * phi, c2q * phi ** 2], axis=1)   # G = G0 (1 + c1 phi) + (G0 q) c2q phi^2
        (G0, b), cov, chi2 = _wlsq(A, y, s)
        q = b / G0
        jq = np.array([-b / G0 ** 2, 1 / G0])
        out["G"] = {"law": "G = G0 (1 + 2.8333 phi + 2.5 q phi^2), phi = phi_MH + phi_MS (eq. 2, nu = 0.5)",
                    "G0_Pa": float(G0), "G0_Pa_std": float(math.sqrt(cov[0, 0])), "q": float(q),
                    "q_std": float(math.sqrt(jq @ cov @ jq)), "chi2_red": chi2, "samples": [r["sample"] for r in g],
                    "paper": {"G0_Pa": materials.G0_Pa, "q": materials.Q_FIT}}
    m = [r for r in records if r.get("Mr_A_per_m_std")]
    if len(m) >= 2:
        x = np.array([r["phi_MS"] for r in m])
        A = np.stack([np.ones_like(x), x], axis=1)
        (a, b), cov, chi2 = _wlsq(A, np.array([r["Mr_A_per_m"] for r in m]),
                                  np.array([r["Mr_A_per_m_std"] for r in m]))
        out["Mr"] = {"law": "Mr = Mr0 + dMr_dphi_MS phi_MS (linear)", "Mr0_A_per_m": float(a),
                     "Mr0_A_per_m_std": float(math.sqrt(cov[0, 0])), "dMr_dphi_MS_A_per_m": float(b),
                     "dMr_dphi_MS_A_per_m_std": float(math.sqrt(cov[1, 1])), "chi2_red": chi2,
                     "samples": [r["sample"] for r in m], "paper": {"Mr0_A_per_m": 21e3, "dMr_dphi_MS_A_per_m": 49e3}}
    c = [r for r in records if r.get("chi0_std") and r["phi_MS"] > 0]
    if len(c) >= 1:
        e = np.array([r["phi_MS"] / (1 - r["phi_MH"]) for r in c])
        y = np.array([r["chi0"] for r in c]) - materials.CHI_MH
        s = np.array([r["chi0_std"] for r in c])
        lm = math.log(materials.MU_E)                 # Gauss-Newton on ln mu_e
        for _ in range(50):
            f = np.exp(lm * e) - 1
            J = (e * np.exp(lm * e))[:, None]
            d, cov, _ = _wlsq(J, y - f, s)
            lm += float(d[0])
            if abs(d[0]) < 1e-12:
                break
        f = np.exp(lm * e) - 1
        J = (e * np.exp(lm * e))[:, None]
        _, cov, _ = _wlsq(J, y - f, s)
        rr = (y - f) / s
        dof = len(y) - 1
        mu = math.exp(lm)
        out["chi0"] = {"law": "chi0 = chi_MH + mu_e^(phi_MS / (1 - phi_MH)) - 1 (eq. 24, chi_MH = 0.03)",
                       "mu_e": mu, "mu_e_std": float(mu * math.sqrt(cov[0, 0])),
                       "chi2_red": float(rr @ rr / dof) if dof > 0 else None, "samples": [r["sample"] for r in c],
                       "paper": {"mu_e": materials.MU_E}}
    return out
