#!/usr/bin/python3
"""Writes the notebooks notebooks/0*.ipynb (unexecuted) from the cells below.

The notebooks are generated so that their code stays reviewable as plain Python here; edit
this file and rerun `/usr/bin/python3 notebooks/make_notebooks.py` rather than editing the
.ipynb by hand. Every figure cell is preceded by a markdown cell with the paper's claim; the
figure cell prints ours ("ours: ...") under the plot.
"""
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = '''\
import os, sys
from pathlib import Path
here = Path.cwd()
for cand in (here, here / "notebooks", Path(os.environ.get("GRANMIX_REPO", ".")) / "notebooks"):
    if (cand / "granmix_nb.py").exists():
        sys.path.insert(0, str(cand.resolve()))
        break
import math
import numpy as np
import matplotlib, matplotlib.ticker
import matplotlib.pyplot as plt
import granmix_nb as nb
%matplotlib inline
S = nb.load_states()
print(S.describe())
NUS = S.nu_levels()
r_A = float(np.nanmedian(S["r_A"]))
PHI = float(np.nanmedian(S["N_B_total"] * S["size_ratio"] ** 3 / S["N_A_total"]))
print(f"r_A = {r_A:g} m, Phi = {PHI:.4g} (paper 0.05), beta_min = {PHI / (1 + PHI):.4f}")'''


def intro(title, body):
    return new_markdown_cell(f"# {title}\n\n{body}\n\n"
                             "Data: the sweep directory in `$GRANMIX_SWEEP` (default `notebooks/data`, "
                             "the small sweep shipped with the repository; see `docs/notebooks.md`). "
                             "With `GRANMIX_SAVE_FIGURES=1` every figure is also written to "
                             "`docs/figures/<name>.png`.")


def fig(claim, code):
    return [new_markdown_cell(claim), new_code_cell(code)]


def build(name, title, body, figures):
    nbk = new_notebook()
    nbk.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbk.metadata["language_info"] = {"name": "python"}
    cells = [intro(title, body), new_code_cell(SETUP)]
    for f in figures:
        cells += f
    for i, c in enumerate(cells):            # stable ids: regenerating changes only what changed
        c["id"] = f"{name.split('_')[0]}-{i:02d}"
    nbk.cells = cells
    nbformat.validate(nbk)
    nbformat.write(nbk, HERE / name)
    return HERE / name


# ============================================================== 01 microscopic (sections 2-4)
MICRO = [
    fig("""## Fig. 1(a): radius ratio and collision time
**paper:** r_B/r_A = Phi^(1/3) ((1-beta)/beta)^(1/3) (Eq. radiusratio) decreases monotonically with
beta, from 1 at beta_min = 0.0476 to 0.13 at beta = 0.957; the smallest collision time t_c (BB
contacts) decreases with beta, so the fines set the time step.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
b = np.linspace(PHI / (1 + PHI), 0.97, 200)
ax.plot(b, nb.size_ratio_of_beta(b, PHI), "k-", lw=1, label="paper's formula (from $\\\\Phi$ and $\\\\beta$)")
mix = S.at_nu(NUS[0])
ax.plot(mix["beta"], mix["size_ratio"], "o", color="C0", label="runs: $r_B/r_A$")
ax.set_ylabel("radius ratio $r_B/r_A$"); nb.beta_axis(ax)
ax2 = ax.twinx(); ax2.grid(False)
ax2.semilogy(b, nb.collision_time(nb.size_ratio_of_beta(b, PHI), r_a=r_A), "r--", lw=1)
ax2.semilogy(mix["beta"], nb.collision_time(mix["size_ratio"], r_a=r_A), "s", color="C3", mfc="none",
             label="$t_c$ (BB)")
ax2.set_ylabel("collision time of two fines $t_c$ [s]", color="C3")
ax.legend(loc="upper center"); ax2.legend(loc="upper right")
nb.save(fig, "fig01a_radius_ratio_tc")
plt.show()
nb.note(f"mixtures at beta = {np.round(np.unique(mix['beta']), 3).tolist()}, "
        f"r_B/r_A = {np.round(np.unique(mix['size_ratio'])[::-1], 3).tolist()}")'''),

    fig("""## Figs. 2 and 3: snapshots
**paper:** A white, B black; rows beta = 0.075, 0.56, 0.96 (r_B/r_A = 0.5, 0.27, 0.14), columns
nu = 0.69 (loose) and 0.82 (dense). Fig. 3 shows the same packings with only the non-rattler
fines: in the loose state most small fines are rattlers 'caged' in the voids of A; in the dense
state many more take part in the contact network.

Here: the smallest and the largest N_B of the sweep that have snapshots (rendered by
`scripts/render_snapshot.py`, rattlers by iterative removal of < 4 contacts).""", '''\
R = nb.renderer()
rows = []
for which in ("smallest", "largest"):
    picks = [nb.pick_snapshot(nu, which) for nu in (0.69, 0.82)]
    if all(p is not None for p in picks) and not any(p[0][0] == r[0][0][0] for r in rows for p in picks):
        rows.append(picks)
if not rows:
    print("no snapshots state_nu0.6900.h5 / state_nu0.8200.h5 under", nb.sweep_dir() / "runs")
else:
    for fines in (False, True):
        fig, axs = plt.subplots(len(rows), 2, figsize=(7, 3.5 * len(rows)), squeeze=False)
        for i, picks in enumerate(rows):
            for j, ((n_b, seed, nu), path) in enumerate(picks):
                s = R.load(path)
                mask = None
                if fines:
                    mask = R.rattler_mask(s) & (s["species"] != 0)
                img = R.render(s, fines_only=fines, mask=mask, size=420)
                axs[i, j].imshow(img); axs[i, j].axis("off")
                beta = n_b / (n_b + int(np.sum(s["species"] == 0)))
                rr = float(np.median(s["radius"][s["species"] != 0]) / np.median(s["radius"][s["species"] == 0]))
                extra = f", {int(mask.sum())} of {int(np.sum(s['species'] != 0))} B" if fines else ""
                axs[i, j].set_title(f"$N_B$={n_b} ($\\\\beta$={beta:.3f}, $r_B/r_A$={rr:.2f}), $\\\\nu$={nu:.2f}{extra}",
                                    fontsize=8)
        fig.tight_layout()
        nb.save(fig, "fig03_snapshots_fines" if fines else "fig02_snapshots")
        plt.show()'''),

    fig("""## Fig. 4: N_B/N_A
**paper:** with increasing beta, N_B/N_A (non-rattlers) first increases, has a maximum and then
decreases, for all nu (the fines that just fit the voids of A are the most efficient; smaller
ones are caged as rattlers). The maximum moves to larger beta with increasing nu; for nu = 0.82 it
seems to saturate. The dashed line N_B^T/N_A^T = beta/(1-beta) (rattlers included) lies above
all, closest to the dense states.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, lambda t: t["N_B"] / t["N_A"])
b = np.linspace(PHI / (1 + PHI), max(0.2, float(np.nanmax(S["beta"]))), 200)
ax.plot(b, b / (1 - b), "k--", lw=1, label="all fines per coarse, $N_B^T/N_A^T$")
nb.beta_axis(ax, ylabel="active fines per active coarse, $N_B/N_A$"); ax.set_yscale("log"); ax.legend(ncol=2)
nb.save(fig, "fig04_NB_over_NA")
plt.show()
for nu in NUS:
    x, y, e, n = S.groups(nu, lambda t: t["N_B"] / t["N_A"])
    if len(x):
        nb.note(f"nu={nu:.2f}: max N_B/N_A = {y.max():.3g} at beta = {x[np.argmax(y)]:.3f}; "
                f"fraction of B active at the largest beta = {S.groups(nu, lambda t: t['N_B'] / t['N_B_total'])[1][-1]:.2f}")'''),

    fig("""## Fig. 5: coordination number C* (rattlers excluded)
**paper:** C* = M_4/N_4 increases with nu at fixed beta; at fixed nu it decreases continuously
with beta (N_4 grows faster than M_4), with an increase again at high beta (when the active B drop
out).""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "C_star")
nb.beta_axis(ax, ylabel="coordination number $C^*$"); ax.legend(ncol=2)
nb.save(fig, "fig05_C_star")
plt.show()
for nu in NUS:
    x, y, e, n = S.groups(nu, "C_star")
    if len(x):
        nb.note(f"nu={nu:.2f}: C* = {y[0]:.3f} at beta={x[0]:.3f}, min {y.min():.3f} at beta={x[np.argmin(y)]:.3f}")'''),

    fig("""## Fig. 6: <r>/r_A, O_1, O_2 (rattlers excluded); dashed: all particles
**paper:** <r>/r_A starts from 1, decreases with beta, faster for higher nu (the inverse of
N_B/N_A), and returns to 1 for beta -> 1 (the B drop out). O_1 and O_2 are < 1 and follow the same
trend. The dashed lines (rattlers included, Eqs. rmomentfull and o1o2eqnfull; one line for all
nu) tend to Phi/(1+Phi) and Phi^2/(1+Phi)^2 for beta -> 1.""", '''\
fig, axs = plt.subplots(1, 3, figsize=(12, 3.6))
b = np.linspace(PHI / (1 + PHI), min(0.96, 1.15 * float(np.nanmax(S["beta"])) + 0.02), 300)
nb.plot_vs(axs[0], S, lambda t: t["mean_r"] / t["r_A"])
axs[0].plot(b, nb.mean_r_T(b, PHI), "k--", lw=1, label="$\\\\langle r\\\\rangle^T/r_A$, all particles (formula)")
nb.plot_vs(axs[1], S, "O1", label=False)
axs[1].plot(b, nb.O1T(b, PHI), "k--", lw=1, label="$O_1^T$, all particles (formula)")
nb.plot_vs(axs[1], S, "O1T", label=False, marker="x", ls="none", ms=4)
nb.plot_vs(axs[2], S, "O2", label=False)
axs[2].plot(b, nb.O2T(b, PHI), "k--", lw=1, label="$O_2^T$, all particles (formula)")
nb.plot_vs(axs[2], S, "O2T", label=False, marker="x", ls="none", ms=4)
for ax, yl in zip(axs, ["$\\\\langle r\\\\rangle/r_A$ (mean radius)", "$O_1$ (moment ratio)", "$O_2$ (moment ratio)"]):
    nb.beta_axis(ax, ylabel=yl); ax.legend(fontsize=8)
fig.tight_layout()
nb.save(fig, "fig06_moments")
plt.show()
nb.note(f"measured O1T/O2T (x) vs Eq. o1o2eqnfull1: max |diff| = "
        f"{np.nanmax(np.abs(S['O1T'] - nb.O1T(S['beta'], PHI))):.2g} / {np.nanmax(np.abs(S['O2T'] - nb.O2T(S['beta'], PHI))):.2g}")
for nu in NUS:
    x, y, e, n = S.groups(nu, lambda t: t["mean_r"] / t["r_A"])
    if len(x):
        nb.note(f"nu={nu:.2f}: min <r>/r_A = {y.min():.3f} at beta={x[np.argmin(y)]:.3f}")'''),

    fig("""## Fig. 7(a): volume fraction of the non-rattlers nu*
**paper:** nu* decreases continuously with beta for every nu (rattlers, mainly B, take volume);
for the reference case nu* ~ nu, and close to jamming nu* ~ 0.98 nu (about 2% rattlers).""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "nu_star")
nb.beta_axis(ax, ylabel="volume fraction of non-rattlers $\\\\nu^*$"); ax.legend(ncol=2)
nb.save(fig, "fig07a_nu_star")
plt.show()
ref = S.select(np.isclose(S["beta"], np.nanmin(S["beta"])))
for nu in NUS:
    r = ref.at_nu(nu)
    if len(r):
        nb.note(f"nu={nu:.2f}, smallest beta={np.nanmin(S['beta']):.4f}: nu*/nu = {np.mean(r['nu_star'] / r['nu']):.4f}, "
                f"rattlers {100 * np.mean(1 - r['N4'] / r['N']):.2f}% of the particles")'''),

    fig("""## Fig. 7(b): jamming point nu_c and its linear fit (Eq. nuceqn)
**paper:** nu_c increases with beta and saturates for beta -> 1. Linear fit
nu_c = nu_c^0 + (nu_c^1 - nu_c^0)(beta - beta_min)/(1 - beta_min) with nu_c^0 = 0.646 (monodisperse)
and the one fit parameter **nu_c^1 = 0.682** (data up to beta = 0.8); nu_c^2 = nu_c^0 (1 + Phi) =
0.678 (Eq. nuceqn1) estimates the beta -> 1 limit.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
first = S.at_nu(NUS[0])                     # nu_c is one number per run
bmin = PHI / (1 + PHI)
ax.plot(first["beta"], first["nu_c"], "o", color="C0", label="runs")
x, y, e, n = S.groups(NUS[0], "nu_c")
mono = first.select(np.isclose(first["beta"], bmin, rtol=1e-3))
nu_c0 = float(np.mean(mono["nu_c"])) if len(mono) else nb.NU_C0
nu_c1 = nb.fit_nu_c1(first["beta"], first["nu_c"], nu_c0=nu_c0, beta_min=bmin)
b = np.linspace(bmin, 1, 100)
ax.plot(b, nb.nu_c_linear(b, nu_c1, nu_c0, bmin), "C0-", label=f"fit: $\\\\nu_c^1$={nu_c1:.4f}")
ax.plot(b, nb.nu_c_linear(b, nb.NU_C1, nb.NU_C0, bmin), "k:", label="paper's line, $\\\\nu_c^1$ = 0.682")
for v, lab, ls in ((nu_c0, "$\\\\nu_c^0$", "--"), (nu_c1, "$\\\\nu_c^1$", "-."), (nu_c0 * (1 + PHI), "$\\\\nu_c^2=\\\\nu_c^0(1+\\\\Phi)$", ":")):
    ax.axhline(v, color="gray", ls=ls, lw=0.8)
    ax.text(0.98, v, lab, ha="right", va="bottom", fontsize=7, color="gray", transform=ax.get_yaxis_transform())
nb.beta_axis(ax, ylabel="jamming volume fraction $\\\\nu_c$"); ax.legend(loc="lower right", fontsize=8)
nb.save(fig, "fig07b_nu_c")
plt.show()
nb.note(f"nu_c^0 = {nu_c0:.4f} (paper 0.646); fitted nu_c^1 = {nu_c1:.4f} (paper 0.682) on beta <= 0.8 "
        f"with beta up to {np.nanmax(first['beta']):.3f}; nu_c^2 = {nu_c0 * (1 + PHI):.4f} (paper 0.678)")'''),
]

# ============================================================== 02 macroscopic (section 5)
MACRO = [
    fig("""## Fig. 8: isotropic fabric F_v (solid) and F_v^T (open, rattlers included)
**paper:** F_v increases with nu at fixed beta; at fixed nu it first increases, then decreases
(the maximum is where the voids of A are optimally filled); in loose systems it decreases with
beta. F_v^T is very close to F_v: the rattlers contribute little.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "Fv")
nb.plot_vs(ax, S, "FvT", open_symbols=True, label=False, ls=":")
nb.beta_axis(ax, ylabel="isotropic fabric $F_v$ (solid), $F_v^T$ (open)"); ax.legend(ncol=2)
nb.save(fig, "fig08_Fv")
plt.show()
nb.note(f"max (F_v^T - F_v)/F_v = {np.nanmax((S['FvT'] - S['Fv']) / S['Fv']):.3g}")
for nu in NUS:
    x, y, e, n = S.groups(nu, "Fv")
    if len(x):
        nb.note(f"nu={nu:.2f}: F_v(beta_min)={y[0]:.3f}, max {y.max():.3f} at beta={x[np.argmax(y)]:.3f}")'''),

    fig("""## Fig. 9(a): ratio of linear compacities chi = c_s(B)/c_s(A) against r_A/r_B
**paper:** chi increases with the size ratio r_A/r_B and depends on nu; fit Eq. csAcsB1:
chi = 1 + (1/Lambda - 1)/2 [1 + erf(a (r_A/r_B - b))], a = 0.25 (nu/nu_c)^4, b = 4.5 + a, with the
maximum 1/Lambda ~ 2.5 reached near jamming. Dashed: chi = 1 (constant compacity).
(Our `chi` is the measured ratio Omega_B C*_B / (Omega_A C*_A); note the paper's fit is 1.14, not 1,
at r_A = r_B and nu = nu_c; docs/analysis.md.)""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
ok = S.select(S["N_B"] > 0)
nb.plot_vs(ax, ok, "chi", x=lambda t: 1 / t["size_ratio"], ls="none")
nb.plot_vs(ax, ok, "chi_fit", x=lambda t: 1 / t["size_ratio"], label=False, marker="", ls="-")
ax.axhline(1, color="k", ls="--", lw=0.8)
ax.axhline(1 / nb.LAMBDA, color="gray", ls=":", lw=0.8)
ax.set_xlabel("inverse radius ratio $r_A/r_B$"); ax.set_ylabel("compacity ratio $\\\\chi$ (lines: paper's fit)")
ax.legend(ncol=2)
nb.save(fig, "fig09a_chi")
plt.show()
d = nb.rel_err(ok["chi_fit"], ok["chi"])
nb.note(f"chi measured {np.nanmin(ok['chi']):.3f} ... {np.nanmax(ok['chi']):.3f}; fit vs measured: "
        f"median |rel diff| {np.median(np.abs(d)):.3f}, max {np.max(np.abs(d)):.3f}")'''),

    fig("""## Fig. 9(b): g_3 (Eq. g_3defnbi2): g_3^chi (solid, chi from Eq. csAcsB1), g_3^1 (open, chi = 1)
**paper:** g_3^chi > 1 for all nu, increases with beta to a maximum, then decreases (like
N_B/N_A); g_3^1 shows a similar trend and is higher. The dashed g_3^T (all particles, chi = 1)
diverges as (1 - beta)^(-2/3). Crosses: the measured F_v/(nu* C*).""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "g3_chi")
nb.plot_vs(ax, S, "g3_1", open_symbols=True, label=False, ms=3, ls=":")
nb.plot_vs(ax, S, "g3", label=False, marker="x", ls="none")
b = np.linspace(PHI / (1 + PHI), min(0.99, max(0.3, float(np.nanmax(S["beta"])) + 0.05)), 200)
ax.plot(b, nb.bidisperse_g(b, 1.0, "g3", PHI), "k--", lw=1, label="$g_3^T$, all particles")
nb.beta_axis(ax, ylabel="fabric factor $g_3$"); ax.legend(ncol=2)
nb.save(fig, "fig09b_g3")
plt.show()
for nu in NUS:
    x, y, e, n = S.groups(nu, "g3_chi")
    x1, y1, e1, n1 = S.groups(nu, "g3_1")
    if len(x):
        nb.note(f"nu={nu:.2f}: max g_3^chi = {y.max():.3f} at beta={x[np.argmax(y)]:.3f}; g_3^1 - g_3^chi at that beta = {y1[np.argmax(y)] - y.max():+.3f}")'''),

    fig("""## Fig. 10: F_v against g_3 nu* C* (Eq. isofabriceq1)
**paper:** (a) with g_3^chi (chi from Eq. csAcsB1): good agreement, errors up to 5% for the
highest densities and beta -> 1; (b) with chi = 1: works only for low nu and up to intermediate
beta, up to 45% error for dense states and high beta; (c) F_v^T against g_3^1 nu C (all
particles, as in earlier work): poor agreement.""", '''\
fig, axs = plt.subplots(1, 3, figsize=(13, 3.9))
nb.parity(axs[0], S, "Fv", "Fv_pred_chi")
axs[0].set_xlabel("$g_3^\\\\chi \\\\nu^* C^*$"); axs[0].set_ylabel("$F_v$"); axs[0].set_title("(a) $\\\\chi$ from the paper's fit")
nb.parity(axs[1], S, "Fv", "Fv_pred_1", label=False)
axs[1].set_xlabel("$g_3^1 \\\\nu^* C^*$"); axs[1].set_title("(b) $\\\\chi=1$")
g3T = lambda t: nb.bidisperse_g(t["beta"], 1.0, "g3", PHI) * t["nu"] * t["C"]
nb.parity(axs[2], S, "FvT", g3T, label=False)
axs[2].set_xlabel("$g_3^{1,T} \\\\nu C$ (all particles)"); axs[2].set_ylabel("$F_v^T$"); axs[2].set_title("(c) with rattlers")
axs[0].legend(fontsize=8)
fig.tight_layout()
nb.save(fig, "fig10_Fv_vs_g3nuC")
plt.show()
for lab, pred, meas in (("(a) chi fit", S["Fv_pred_chi"], S["Fv"]), ("(b) chi=1", S["Fv_pred_1"], S["Fv"]),
                        ("(c) all particles", g3T(S), S["FvT"])):
    d = nb.rel_err(pred, meas)
    nb.note(f"{lab}: max |pred/meas - 1| = {np.max(np.abs(d)):.3f}, mean {np.mean(d):+.3f}")'''),

    fig("""## Fig. 11(a): pressure p_n = 2 r_A P / k
**paper:** p_n increases with nu at fixed beta and decreases systematically with beta at fixed
nu (like nu*).""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "p_n")
nb.beta_axis(ax, ylabel="pressure $p_n = 2 r_A P/k$"); ax.legend(ncol=2)
nb.save(fig, "fig11a_p_n")
plt.show()
for nu in NUS:
    x, y, e, n = S.groups(nu, "p_n")
    if len(x):
        nb.note(f"nu={nu:.2f}: p_n from {y[0]:.4f} (beta={x[0]:.3f}) to {y[-1]:.4f} (beta={x[-1]:.3f})")'''),

    fig("""## Fig. 11(b): p = 2 <r> P / k (solid) and Eq. pstarmain without the second term (open)
**paper:** for the smallest beta p_n = p; p decreases much faster than p_n with beta (both p_n and
<r> decrease); p follows the trend of C*. The prediction (Eq. pstarmain, gamma_p = 0) slightly
over-predicts, mainly in the dense regime and for the monodisperse case.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "p")
nb.plot_vs(ax, S, "p_pred", open_symbols=True, label=False, ls=":")
nb.beta_axis(ax, ylabel="pressure $p$ (solid), predicted (open)"); ax.legend(ncol=2)
nb.save(fig, "fig11b_p")
plt.show()
for nu in NUS:
    sub = S.at_nu(nu)
    d = nb.rel_err(sub["p_pred"], sub["p"])
    nb.note(f"nu={nu:.2f}: p_pred/p - 1 from {d.min():+.3f} to {d.max():+.3f}")'''),

    fig("""## Fig. 11(c, d): the two terms of Eq. stresseqmodify
**paper:** (c) <r><l_c><delta_c>/<r^3> increases with nu (fixed beta) and decreases with beta
(fixed nu) except for very high nu and beta; (d) the fluctuation term <r><l'_c delta'_c>/<r^3>
increases with both nu and beta and is very small: the decrease of p with beta comes from the
first term and C*. (granmix: p4 = C* nu*/(4 pi) (term_mean + term_fluct), the paper's 2 pi counts
each contact once; docs/analysis.md.)""", '''\
fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
nb.plot_vs(axs[0], S, "term_mean")
nb.plot_vs(axs[1], S, "term_fluct", label=False)
nb.beta_axis(axs[0], ylabel="$\\\\langle r\\\\rangle\\\\langle l_c\\\\rangle\\\\langle\\\\delta_c\\\\rangle/\\\\langle r^3\\\\rangle$")
nb.beta_axis(axs[1], ylabel="$\\\\langle r\\\\rangle\\\\langle l_c'\\\\delta_c'\\\\rangle/\\\\langle r^3\\\\rangle$")
axs[0].legend(ncol=2)
fig.tight_layout()
nb.save(fig, "fig11cd_p_terms")
plt.show()
chk = S["C_star"] * S["nu_star"] / (4 * np.pi) * (S["term_mean"] + S["term_fluct"])
nb.note(f"|term_fluct/term_mean| <= {np.nanmax(np.abs(S['term_fluct'] / S['term_mean'])):.3g}; "
        f"identity p4 = C* nu*/(4 pi)(sum): max rel diff {np.nanmax(np.abs(chk / S['p4'] - 1)):.2g}")'''),

    fig("""## Fig. 12(a): measured p_0
**paper:** p_0 ~ 0.043 for uniform size distributions (dashed: the monodisperse value) but it is
not constant for the wide bidisperse mixtures. (granmix: p_0 = nu_c g_p D / (2 pi) with g_p
measured per state and D fitted per mixture; docs/analysis.md.)""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "p0_measured")
ax.axhline(nb.P0_PAPER, color="k", ls="--", lw=1, label="paper, monodisperse: 0.043")
nb.beta_axis(ax, ylabel="pressure factor $p_0$"); ax.legend(ncol=2)
nb.save(fig, "fig12a_p0")
plt.show()
nb.note(f"p_0 at the smallest beta: {np.nanmean(S.select(np.isclose(S['beta'], np.nanmin(S['beta'])))['p0_measured']):.4f} "
        f"(paper 0.043); range {np.nanmin(S['p0_measured']):.4f} ... {np.nanmax(S['p0_measured']):.4f}")'''),

    fig("""## Fig. 12(b): p against Eq. pstarmain without the second term
**paper:** a perfect prediction of the measured p; only for highly dense cases a maximum error of
a few percent (the neglected gamma_p term).""", '''\
fig, ax = plt.subplots(figsize=(4.6, 4.2))
nb.parity(ax, S, "p", "p_pred")
ax.set_xlabel("predicted pressure ($\\\\gamma_p = 0$)"); ax.set_ylabel("measured pressure $p$"); ax.legend(fontsize=8)
nb.save(fig, "fig12b_p_vs_pred")
plt.show()
d = nb.rel_err(S["p_pred"], S["p"])
nb.note(f"max |p_pred/p - 1| = {np.max(np.abs(d)):.3f}; with p_0* = 0.043 instead of the measured p_0: "
        f"{np.max(np.abs(nb.rel_err(S.get('p_pred_p0star'), S['p']))):.3f}")'''),
]

# ============================================================== 03 bulk modulus (section 6, appendix C)
BULK = [
    fig("""## Fig. 13(a): bulk modulus K against beta, with Eq. Bpredict
**paper:** K increases with nu. For loose states (nu = 0.69, 0.72) K mostly decreases with beta
towards the beta -> 1 limit (arrows: K with all B removed). For dense states K rises to a
maximum, then falls; the maximum moves to larger beta and grows with nu: **up to ~+20%** by
replacing 5/105 of the volume by fines (abstract). Eq. Bpredict (open) agrees excellently.
(granmix: `K_pred` is Eq. Bpredict with the factor 2 that belongs to C* counting each contact
once removed; `K_pred_literal` is the formula as printed, right panel; docs/validation.md.)""", '''\
fig, axs = plt.subplots(1, 2, figsize=(11, 3.9))
ax = axs[0]
nb.plot_vs(ax, S, "K")
nb.plot_vs(ax, S, "K_pred", open_symbols=True, label=False, ls=":")
for nu in NUS:
    x, y, e, n = S.groups(nu, "K_beta1")
    if len(x):
        ax.plot([1.0], [np.mean(y)], "<", color=nb.nu_color(nu), ms=7)
nb.beta_axis(ax, ylabel="bulk modulus $K$ (solid), predicted (open)")
ax.plot([], [], "<", color="gray", label="fines removed")
ax.legend(ncol=2)
nb.parity(axs[1], S, "K", "K_pred", label=False)
axs[1].plot(S["K_pred_literal"], S["K"], "x", color="gray", ms=4, label="formula as printed")
axs[1].set_xlabel("predicted bulk modulus (paper's formula)"); axs[1].set_ylabel("measured bulk modulus $K$"); axs[1].legend(fontsize=8)
fig.tight_layout()
nb.save(fig, "fig13a_K")
plt.show()
for nu in NUS:
    x, y, e, n = S.groups(nu, "K")
    if len(x):
        nb.note(f"nu={nu:.2f}: K(beta_min)={y[0]:.3f}, max {y.max():.3f} at beta={x[np.argmax(y)]:.3f} "
                f"({100 * (y.max() / y[0] - 1):+.1f}%), K at the largest beta {100 * (y[-1] / y[0] - 1):+.1f}%")
d = nb.rel_err(S["K_pred"], S["K"])
nb.note(f"K_pred/K - 1: mean {np.mean(d):+.3f}, max |.| {np.max(np.abs(d)):.3f}; K_pred_literal/K: "
        f"{np.nanmean(S['K_pred_literal'] / S['K']):.2f} on average")'''),

    fig("""## Fig. 13(b): K for the two limits: beta = beta_min (solid) and beta = 1 (open, all B removed)
**paper:** both limits are monodisperse; K(beta = 1) (5% fewer particles, volume fraction
nu/1.05) is smaller than K(beta_min), the two lines are parallel; the maximum K over beta at each
nu (dots) does not lie between the two extremes.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.8))
bmin = np.nanmin(S["beta"])
lo = S.select(np.isclose(S["beta"], bmin))
nus, k0, k1, kmax = [], [], [], []
for nu in NUS:
    a = lo.at_nu(nu)
    x, y, e, n = S.groups(nu, "K")
    if len(a) and len(x):
        nus.append(nu); k0.append(np.mean(a["K"])); k1.append(np.nanmean(a["K_beta1"])); kmax.append(y.max())
nus, k0, k1, kmax = map(np.array, (nus, k0, k1, kmax))
ax.plot(nus, k0, "ko", label=f"$\\\\beta$={bmin:.4f} (smallest)")
ax.plot(nus, k1, "ko", mfc="none", label="$\\\\beta=1$ (B removed)")
ax.plot(nus, kmax, "r.", ms=9, label="max over $\\\\beta$")
slopes = []
for k, ls in ((k0, "-"), (k1, "--")):
    if len(nus) > 1:
        c = np.polyfit(nus, k, 1); slopes.append(c[0])
        ax.plot(nus, np.polyval(c, nus), "k" + ls, lw=0.8)
ax.set_xlabel("volume fraction $\\\\nu$"); ax.set_ylabel("bulk modulus $K$"); ax.legend()
nb.save(fig, "fig13b_K_limits")
plt.show()
nb.note(f"K(beta=1)/K(beta_min) = {np.round(k1 / k0, 3).tolist()}; linear slopes dK/dnu = {np.round(slopes, 2).tolist()}")
nb.note(f"max over beta above K(beta_min) at nu = {[float(v) for v in nus[kmax > k0 * 1.0001]]}")'''),

    fig("""## Fig. 14(a): partial bulk moduli K_AA (big symbols) and K_AB (small symbols)
**paper:** K = K_AA + K_AB + K_BB with K_BB negligible. K_AA stays almost constant with beta
(slightly decreasing for the smallest nu); K_AB is small for loose systems (B mostly rattlers);
for high density K_AB increases with beta, then decreases: the trend of K comes from the AB
contacts, its value from the AA network.""", '''\
fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
nb.plot_vs(axs[0], S, "K_AA", ms=6)
nb.plot_vs(axs[1], S, "K_AB", ms=3, label=False)
nb.beta_axis(axs[0], ylabel="coarse-coarse part $K_{AA}$"); nb.beta_axis(axs[1], ylabel="coarse-fine part $K_{AB}$")
axs[0].legend(ncol=2)
fig.tight_layout()
nb.save(fig, "fig14a_K_AA_AB")
plt.show()
nb.note(f"max |K_BB|/K = {np.nanmax(np.abs(S['K_BB'] / S['K'])):.3g}; "
        f"max |K_AA + K_AB + K_BB - K|/K = {np.nanmax(np.abs(S['K_AA'] + S['K_AB'] + S['K_BB'] - S['K']) / S['K']):.2g}")
for nu in NUS:
    x, y, e, n = S.groups(nu, "K_AB")
    if len(x):
        nb.note(f"nu={nu:.2f}: K_AB max {y.max():.3f} at beta={x[np.argmax(y)]:.3f}")'''),

    fig("""## Fig. 14(b): g_s (Eq. g_sdefnbi2)
**paper:** g_s starts from 1 and decreases with beta; g_s = 1 is recovered for small densities
at larger beta (B are rattlers); for dense states it decreases continuously and reaches 0.75.
The dashed g_s^T (all particles, chi = 1) diverges as (1 - beta)^(-1/3). Neglecting g_s
over-predicts K by as much as 25%.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "g_s")
nb.plot_vs(ax, S, "g_s_1", open_symbols=True, label=False, ms=3, ls=":")
b = np.linspace(PHI / (1 + PHI), min(0.99, max(0.3, float(np.nanmax(S["beta"])) + 0.05)), 200)
ax.plot(b, nb.bidisperse_g(b, 1.0, "gs", PHI), "k--", lw=1, label="$g_s^T$, all particles")
nb.beta_axis(ax, ylabel="stiffness factor $g_s$ (open: $\\\\chi=1$)"); ax.legend(ncol=2)
nb.save(fig, "fig14b_g_s")
plt.show()
for nu in NUS:
    x, y, e, n = S.groups(nu, "g_s")
    if len(x):
        nb.note(f"nu={nu:.2f}: min g_s = {y.min():.3f} at beta={x[np.argmin(y)]:.3f}")'''),

    fig("""## Fig. 15: K against r_B/r_A, with the lattice void ratios of appendix A
**paper:** dashed vertical lines: the r_B/r_A that just fills the void of A in a triangle
(0.1547), tetrahedron (0.2247), square (0.4142) and cubic (0.7321) arrangement. For dense
assemblies K has its maximum near the tetrahedral ratio; as the system gets looser the maximum
moves to larger r_B/r_A (cubic-like). The fines matter in the intermediate regime
1/2 > r_B/r_A > 1/5.""", '''\
fig, ax = plt.subplots(figsize=(5.5, 3.8))
nb.plot_vs(ax, S, "K", x="size_ratio")
for name, v in nb.LATTICE.items():
    ax.axvline(v, color="gray", ls="--", lw=0.8)
    ax.text(v, 1.0, name, rotation=90, va="top", ha="right", fontsize=7, color="gray", transform=ax.get_xaxis_transform())
ax.set_xscale("log"); ax.set_xlim(0.1, 1.1)
ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
ax.set_xticks([0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0])
ax.set_xlabel("radius ratio $r_B/r_A$"); ax.set_ylabel("bulk modulus $K$"); ax.legend(ncol=2, loc="lower left")
nb.save(fig, "fig15_K_vs_size_ratio")
plt.show()
for nu in NUS:
    x, y, e, n = S.groups(nu, "K", x="size_ratio")
    if len(x):
        nb.note(f"nu={nu:.2f}: max K at r_B/r_A = {x[np.argmax(y)]:.3f}")
nb.note(f"r_B/r_A covered: {np.nanmin(S['size_ratio']):.3f} ... {np.nanmax(S['size_ratio']):.3f}")'''),

    fig("""## Fig. C1(a): mean normalised overlap <Delta_c> against ln(nu/nu_c) (Eq. volumefraction)
**paper:** <Delta_c> = D ln(nu/nu_c), a line through the origin with slope **D = 0.425**.""", '''\
fig, ax = plt.subplots(figsize=(5, 3.8))
x = np.log(S["nu"] / S["nu_c"])
for nu in NUS:
    m = np.isclose(S.nu_of_rows(), nu)
    ax.plot(x[m], S["mean_Delta"][m], "o", color=nb.nu_color(nu), ms=5, label=f"$\\\\nu$={nu:.2f}")
D = nb.fit_D(S["mean_Delta"], S["nu"], S["nu_c"])
t = np.linspace(0, np.nanmax(x) * 1.05, 10)
ax.plot(t, D * t, "k-", lw=1, label=f"fit: D = {D:.3f}")
ax.plot(t, nb.D_PAPER * t, "k:", lw=1, label="paper: D = 0.425")
ax.set_xlabel("$\\\\ln(\\\\nu/\\\\nu_c)$"); ax.set_ylabel("mean normalised overlap $\\\\langle\\\\Delta_c\\\\rangle$"); ax.legend(fontsize=8)
nb.save(fig, "figC1a_Delta_vs_ln_nu")
plt.show()
nb.note(f"D = {D:.4f} (paper 0.425); per-mixture D_fit: {np.round(np.unique(S['D_fit']), 4).tolist()}")'''),

    fig("""## Fig. C1(b): g_p
**paper:** g_p measured with the assumption that the force on a particle is proportional to the
square of its contacts (Eq. g_pdefnbi21; open) is in close agreement with the analytical
expression (Eq. g_pdefnbi2, lines). Solid: g_p of Eq. pfinaleqn1 from the measured overlaps.
(granmix uses r_B, not r_B^3, in the numerator of Eq. g_pdefnbi2; docs/analysis.md.)""", '''\
fig, ax = plt.subplots(figsize=(5, 3.6))
nb.plot_vs(ax, S, "g_p")
nb.plot_vs(ax, S, "g_p_contacts", open_symbols=True, label=False, ls="none", ms=6)
nb.plot_vs(ax, S, "g_p_pred", label=False, marker="", ls="--")
nb.beta_axis(ax, ylabel="pressure factor $g_p$"); ax.legend(ncol=2)
nb.save(fig, "figC1b_g_p")
plt.show()
nb.note(f"g_p_contacts vs Eq. g_pdefnbi2: max |rel diff| {np.max(np.abs(nb.rel_err(S['g_p_pred'], S['g_p_contacts']))):.3f}; "
        f"vs overlaps (Eq. pfinaleqn1): {np.max(np.abs(nb.rel_err(S['g_p_pred'], S['g_p']))):.3f}")'''),
]

# ============================================================== 04 pores
PORES = [
    fig("""## Pore bodies and throats of the A skeleton
**paper (section 'Qualitative results', appendix A):** most pores formed by A lie between a cubic
and a tetrahedral local structure, i.e. they hold fines of r_8 = 0.732 r_A down to r_6 = 0.225
r_A; the typical pore size is r_p/r_A ~ (r_8 + r_6)/2 ~ 0.48. Fines smaller than
r_4 = 0.414 r_A escape through square throats, smaller than r_3 = 0.155 r_A even through the
smallest triangular throats. Compression shrinks all pores, shifting the phenomenology to smaller
r_B.

Here: `granmix pores SNAP --species A` (the regular triangulation of the A particles; docs/pores.md)
on the smallest and the largest N_B of the sweep at nu = 0.69 and 0.82, or the shipped CSV next to
the snapshot when no binary with `pores` is built. Histograms of body (largest sphere in the
pore) and throat (largest circle in the facet) radii over r_A, with the mixtures' r_B/r_A (red)
and the lattice ratios (gray).""", '''\
import tempfile
cache = tempfile.mkdtemp(prefix="granmix_nb_pores_")
mixtures = np.unique(S["size_ratio"])
picks = []
for which in ("smallest", "largest"):
    for nu in (0.69, 0.82):
        p = nb.pick_snapshot(nu, which)
        if p is not None and p not in picks:
            picks.append(p)
results = {}
for (n_b, seed, nu), path in picks:
    bodies, throats, src = nb.pores_of(path, "A", cache)
    if bodies is None:
        print(src); continue
    ra = float(nb.read_snapshot(path)["radius"].max())
    results[(n_b, seed, nu)] = (bodies / ra, throats / ra)
    print(f"N_B={n_b} seed={seed} nu={nu:.2f}: {len(bodies)} bodies, {len(throats)} throats ({src})")
if results:
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.8))
    bins = np.linspace(0, 0.9, 61)
    for (n_b, seed, nu), (bo, th) in results.items():
        ls = "-" if n_b == min(k[0] for k in results) else "--"
        lab = f"$N_B$={n_b}, $\\\\nu$={nu:.2f}"
        axs[0].hist(bo, bins=bins, histtype="step", density=True, color=nb.nu_color(nu), ls=ls, label=lab)
        axs[1].hist(th, bins=bins, histtype="step", density=True, color=nb.nu_color(nu), ls=ls, label=lab)
    for ax, t in zip(axs, ("pore bodies", "pore throats")):
        for v in mixtures:
            ax.axvline(v, color="r", lw=0.6, alpha=0.5)
        for name, v in nb.LATTICE.items():
            ax.axvline(v, color="gray", ls=":", lw=1)
            ax.text(v, 0.98, name, rotation=90, va="top", ha="right", fontsize=7, color="gray", transform=ax.get_xaxis_transform())
        ax.set_xlabel("radius / $r_A$"); ax.set_ylabel("probability density"); ax.set_title(t)
    axs[0].plot([], [], color="r", lw=0.6, label="$r_B/r_A$ of the mixtures")
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    nb.save(fig, "pores_histograms")
    plt.show()
    for k, (bo, th) in results.items():
        nb.note(f"N_B={k[0]}, nu={k[2]:.2f}: median body {np.median(bo):.3f} r_A (paper's typical pore 0.48), "
                f"median throat {np.median(th):.3f} r_A, throats < r_3: {np.mean(th < nb.LATTICE['triangle']):.2f}")'''),

    fig("""## Which fines fit, which escape
**paper:** for r_B > r_8 every fine in a pore carries load; below r_8 more and more pores lose
contact with their caged fines; below r_4 (and r_3) the fines escape through the throats; the
bulk modulus is maximal where the fines just fit (K max near the tetrahedral ratio for dense
states, towards the cubic one for loose states).

Here, for each snapshot's A skeleton: the fraction of pore bodies larger than r_B (a fine of that
size fits loosely, i.e. is likely a rattler) and the fraction of throats narrower than r_B (a
fine cannot pass), against r_B/r_A.""", '''\
if results:
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    rr = np.logspace(np.log10(0.08), 0, 200)
    for (n_b, seed, nu), (bo, th) in results.items():
        ls = "-" if n_b == min(k[0] for k in results) else "--"
        c = nb.nu_color(nu)
        ax.plot(rr, [np.mean(bo > r) for r in rr], color=c, ls=ls, label=f"bodies > $r_B$, $N_B$={n_b}, $\\\\nu$={nu:.2f}")
        ax.plot(rr, [np.mean(th < r) for r in rr], color=c, ls=ls, lw=2.5, alpha=0.5)
    for v in mixtures:
        ax.axvline(v, color="r", lw=0.6, alpha=0.5)
    for name, v in nb.LATTICE.items():
        ax.axvline(v, color="gray", ls=":", lw=1)
    ax.set_xscale("log"); ax.set_xlabel("$r_B/r_A$"); ax.set_ylabel("fraction")
    ax.set_title("thin: bodies larger than $r_B$; thick: throats narrower than $r_B$", fontsize=8)
    ax.legend(fontsize=6)
    nb.save(fig, "pores_fit_escape")
    plt.show()
    for v in mixtures:
        k = max(results, key=lambda kk: kk[2])
        bo, th = results[k]
        nb.note(f"r_B/r_A={v:.3f} at nu={k[2]:.2f}: bodies > r_B {np.mean(bo > v):.2f}, throats < r_B {np.mean(th < v):.2f}")
else:
    print("no pore data")'''),
]

# ============================================================== 05 accuracy and speed
ACCURACY = [
    fig("""## Tables of the accuracy and speed studies (docs/data/*.csv)
The benchmark and validation studies write their tables to `docs/data/` (docs/performance.md,
docs/validation.md). Each table found there is listed and, where it has a recognised layout,
plotted. If there is none, the cell says what to run.""", '''\
import glob, csv
repo = nb.REPO
tables = sorted(glob.glob(str(repo / "docs" / "data" / "*.csv")) + glob.glob(str(repo / "docs" / "data" / "*" / "*.csv")))
if not tables:
    print("No tables in docs/data/. To make them:\\n"
          "  build/release/bench/bench_engine --benchmark_out=docs/data/bench_engine.csv --benchmark_out_format=csv\\n"
          "  build/release/bench/bench_scaling --benchmark_out=docs/data/bench_scaling.csv --benchmark_out_format=csv\\n"
          "  /usr/bin/python3 bench/lammps/compare.py   (LAMMPS side by side, docs/performance.md)\\n"
          "  bash bench/validation/run_paper.sh          (paper sweep -> docs/data/paper/states.csv)")
for t in tables:
    rows = list(csv.reader(open(t)))
    print(f"{Path(t).relative_to(repo)}: {len(rows) - 1} rows; columns: {', '.join(rows[0][:12])}{' ...' if len(rows[0]) > 12 else ''}")
    tab = nb.read_csv(t)
    if "name" in tab and ("real_time" in tab or "cpu_time" in tab):
        y = tab["real_time"] if "real_time" in tab else tab["cpu_time"]
        fig, ax = plt.subplots(figsize=(7, 0.25 * len(y) + 1))
        ax.barh(range(len(y)), y); ax.set_yticks(range(len(y))); ax.set_yticklabels(tab["name"], fontsize=6)
        ax.set_xlabel(f"time [{tab['time_unit'][0] if 'time_unit' in tab else ''}]"); ax.set_title(Path(t).name)
        nb.save(fig, "bench_" + Path(t).stem)
        plt.show()'''),

    fig("""## Accuracy study: each numerical setting against its reference (docs/data/accuracy/)
**paper:** dt = t_c/50; isotropic loading at a small strain rate (quasi-static); relaxation
until the kinetic energy is almost zero; no mass scaling. These are the paper's choices, not
studied there. Here (docs/accuracy.md): the relative change of K, p and C* when one setting is
varied from its reference (mixture `mix` solid, monodisperse `mono` open; nu = 0.72 and 0.80),
and the speed-up it buys; stability.csv: which time steps complete.""", '''\
acc = nb.REPO / "docs" / "data" / "accuracy" / "accuracy.csv"
if not acc.exists():
    print("no docs/data/accuracy/accuracy.csv: run the accuracy study of docs/accuracy.md "
          "(scripts/accuracy_report.py --csv docs/data/accuracy/accuracy.csv)")
else:
    A = nb.read_csv(acc)
    settings = [x for x in dict.fromkeys(A["setting"].tolist())]
    ncol = 3
    nrow = int(math.ceil(len(settings) / ncol))
    fig, axs = plt.subplots(nrow, ncol, figsize=(13, 3.2 * nrow), squeeze=False)
    for ax, st in zip(axs.flat, settings):
        for system, mfc in (("mix", None), ("mono", "none")):
            for col, c in (("rel_K", "C0"), ("rel_p", "C1"), ("rel_C_star", "C2")):
                for nu, mk in ((0.72, "o"), (0.8, "s")):
                    m = (A["setting"] == st) & (A["system"] == system) & np.isclose(A["nu"], nu) & (A["value"] != A["reference"])
                    if m.any():
                        o = np.argsort(A["value"][m])
                        ax.plot(A["value"][m][o], np.abs(A[col][m][o]), marker=mk, color=c, mfc=mfc or c, ms=4, lw=0.8,
                                label=f"|{col}| {system} $\\\\nu$={nu}" if st == settings[0] else None)
        ref = A["reference"][A["setting"] == st][0]
        ax.set_title(f"{st} (reference {ref:g}; its own value not shown)", fontsize=8)
        v = A["value"][A["setting"] == st]
        if st != "seed" and np.nanmin(v) > 0 and np.nanmax(v) / np.nanmin(v) > 3:
            ax.set_xscale("log")
        ax.set_xticks(np.unique(v))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_yscale("log"); ax.set_ylabel("relative change")
    for ax in list(axs.flat)[len(settings):]:
        ax.axis("off")
    axs[0, 0].legend(fontsize=5, ncol=2)
    fig.tight_layout()
    nb.save(fig, "accuracy_settings")
    plt.show()
    for st in settings:
        m = (A["setting"] == st) & (A["value"] != A["reference"])
        if m.any():
            k = np.argmax(np.abs(A["rel_K"][m]))
            nb.note(f"{st}: max |rel K| {abs(A['rel_K'][m][k]):.3g} ({A['system'][m][k]}, value {A['value'][m][k]:g}), "
                    f"speed-up up to {np.nanmax(A['speedup'][m]):.3g}")
    stab = acc.parent / "stability.csv"
    if stab.exists():
        T = nb.read_csv(stab)
        for i in range(len(T["system"])):
            nb.note(f"stability: {T['system'][i]} dt_fraction {T['dt_fraction'][i]:g}: "
                    f"{'completed' if T['completed'][i] == 1 else 'failed'} in {T['wall_s'][i]:g} s {T['message'][i] if isinstance(T['message'][i], str) else ''}")'''),

    fig("""## Seed-to-seed scatter of the sweep
**paper:** one sample per mixture (N_A = 1000); no error bars are given. Our sweeps run up to two
seeds per mixture: the relative standard deviation between seeds is the statistical accuracy of a
single run at this system size (docs/validation.md).""", '''\
seeds = sorted(set(S["seed"].astype(int).tolist()))
if len(seeds) < 2:
    print("one seed per mixture in this sweep: no scatter to show (run examples/paper-seed2.toml)")
else:
    fig, axs = plt.subplots(1, 4, figsize=(14, 3.4))
    for ax, col in zip(axs, ("K", "C_star", "p", "N_B")):
        for nu in NUS:
            x, y, e, n = S.groups(nu, col)
            m = n > 1
            if m.any():
                ax.plot(x[m], e[m] / np.abs(y[m]), "o-", color=nb.nu_color(nu), ms=4, label=f"$\\\\nu$={nu:.2f}")
        nb.beta_axis(ax, ylabel=f"std/mean of {col} over seeds"); ax.set_yscale("log")
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    nb.save(fig, "accuracy_seed_scatter")
    plt.show()
    for col in ("K", "C_star", "p", "nu_c"):
        rel = []
        for nu in NUS:
            x, y, e, n = S.groups(nu, col)
            rel += list((e / np.abs(y))[n > 1])
        nb.note(f"{col}: median relative scatter between seeds {np.median(rel):.3g}, max {np.max(rel):.3g}")'''),

    fig("""## Quality of the static states
**paper:** states are relaxed until the kinetic energy is almost zero; K from a perturbation
small enough to prevent contact rearrangements (dnu ~ 0.00015). Here: the force residual of the
relaxation (max |F_i| / <|f_c|>, FIRE target 1e-6), whether it converged, and how many contacts
the perturbation changed.""", '''\
fig, axs = plt.subplots(1, 2, figsize=(10, 3.4))
nb.plot_vs(axs[0], S, "relax_force_ratio", ls="none")
axs[0].set_yscale("log"); nb.beta_axis(axs[0], ylabel="relaxed: max|F|/<|f_c|>")
nb.plot_vs(axs[1], S, "K_contacts_changed", ls="none", label=False)
nb.beta_axis(axs[1], ylabel="contacts changed by the K perturbation")
axs[0].legend(fontsize=8, ncol=2)
fig.tight_layout()
nb.save(fig, "accuracy_relaxation")
plt.show()
conv = S.get("relax_converged")
nb.note(f"{int(np.nansum(conv == 1))} of {len(S)} states converged; force ratio median {np.nanmedian(S['relax_force_ratio']):.2g}, "
        f"max {np.nanmax(S['relax_force_ratio']):.2g}; relaxation methods: {sorted(set(S['relax_method'].tolist())) if 'relax_method' in S else '?'}")'''),

    fig("""## Speed: wall time of the runs
**paper:** "due to computational limitations, the simulations were performed up to beta = 0.957"
(the fines set the time step: t_c ~ r_B^(3/2)). Here: wall time per run and the cost per
particle-step of the loading/unloading from each run's run.json.""", '''\
info = []
for r in nb.run_dirs():
    f = r / "run.json"
    if f.exists():
        j = nb.read_json(f)
        nbv = nb.run_key(r)[0]
        t = j.get("timings_s", {})
        steps = j.get("unloading", {}).get("steps", float("nan"))
        n_a = 1000
        for line in j.get("config", "").splitlines():
            if line.startswith("n_a"):
                n_a = int(line.split("=")[1])
        info.append((nbv, n_a + nbv, j.get("wall_s", float("nan")), t.get("load_unload_s", float("nan")), steps))
if not info:
    print("no run.json under", nb.sweep_dir() / "runs")
else:
    a = np.array(info, dtype=float)
    a = a[np.argsort(a[:, 1])]
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.4))
    axs[0].loglog(a[:, 1], a[:, 2], "o", label="whole run")
    axs[0].loglog(a[:, 1], a[:, 3], "s", mfc="none", label="load + unload")
    axs[0].set_xlabel("$N^T$"); axs[0].set_ylabel("wall time [s]"); axs[0].legend()
    ns = a[:, 3] / (a[:, 4] * a[:, 1]) * 1e9
    axs[1].semilogx(a[:, 1], ns, "o")
    axs[1].set_xlabel("$N^T$"); axs[1].set_ylabel("ns per particle-step (load/unload)")
    for ax in axs:
        ticks = np.unique(a[:, 1])
        ax.set_xticks(ticks); ax.set_xticklabels([str(int(t)) for t in ticks], rotation=45, fontsize=7)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    fig.tight_layout()
    nb.save(fig, "speed_runs")
    plt.show()
    for row, v in zip(a, ns):
        nb.note(f"N^T={int(row[1])}: {row[2]:.0f} s, {int(row[4])} steps in load/unload, {v:.0f} ns/particle-step")'''),
]


def main():
    out = [
        build("01_microscopic.ipynb", "Microscopic quantities (paper sections 2-4)",
              "Radius ratio, snapshots (Figs. 2, 3), rattlers N_B/N_A, coordination number C*, "
              "moments <r>/r_A, O_1, O_2, the non-rattler volume fraction nu* and the jamming point nu_c.",
              MICRO),
        build("02_macroscopic.ipynb", "Macroscopic quantities: fabric and pressure (paper section 5)",
              "F_v and F_v^T, the compacity ratio chi, g_3, F_v against g_3 nu* C*, p_n, p and its "
              "decomposition, p_0 and p against Eq. (pstarmain).", MACRO),
        build("03_bulk_modulus.ipynb", "Bulk modulus (paper section 6, 'qualitative results', appendix C)",
              "K against beta with Eq. (Bpredict), K for the two limits, K_AA and K_AB, g_s, K against "
              "r_B/r_A with the lattice ratios, <Delta_c> against ln(nu/nu_c) and g_p.", BULK),
        build("04_pores.ipynb", "Pore geometry of the coarse skeleton",
              "Pore bodies and throats of the A particles (granmix pores) against the size of the fines.",
              PORES),
        build("05_accuracy_speed.ipynb", "Accuracy and speed",
              "Benchmark tables of docs/data/, seed-to-seed scatter, relaxation quality and run times "
              "of the sweep.", ACCURACY),
    ]
    for p in out:
        print(p.relative_to(HERE.parent))


if __name__ == "__main__":
    main()
