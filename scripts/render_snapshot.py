#!/usr/bin/python3
"""Renders a granmix snapshot like the paper's Figs. 2 and 3: A white, B black, shaded
spheres seen from a corner of the periodic box (orthographic ray-cast with a z-buffer in
numpy), the box edges drawn where they are in front.

usage: /usr/bin/python3 scripts/render_snapshot.py SNAP.h5 OUT.png [--fines-only]
           [--analysis ANALYZE.json] [--size 700] [--azimuth 35] [--elevation 25] [--title T]

--fines-only shows only the non-rattler fines (species B), as Fig. 3. Rattlers are found by
iterative removal of particles with fewer than 4 contacts (contacts by a cell-list search in
numpy, minimum image), or read from `granmix analyze SNAP --per-particle --out ANALYZE.json`
(its `non_rattler` array) with --analysis.

From Python (a notebook): `img = render(snap_dict_or_path, fines_only=True)` returns an RGB
float array; `rattler_mask(...)`, `contacts(...)` are the pieces.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np


# ---------------------------------------------------------------- input
def load(path):
    import h5py
    with h5py.File(path, "r") as f:
        if "h5md" in f:  # format version 2 (docs/format.md): frame 0 of the H5MD particle group
            g = f["particles/trajectory"]
            pos = np.asarray(g["position/value"][0], dtype=float)
            rad = np.asarray(g["radius"][...], dtype=float)
            sp = np.asarray(g["species"][...], dtype=int)
            L = np.diag(np.asarray(g["box/edges/value"][0], dtype=float)).copy()
        else:  # version 1
            pos = np.asarray(f["particles/position"][...], dtype=float)
            rad = np.asarray(f["particles/radius"][...], dtype=float)
            sp = np.asarray(f["particles/species"][...], dtype=int)
            L = np.asarray(f["box"].attrs["lengths"], dtype=float)
    return {"position": np.mod(pos, L), "radius": rad, "species": sp, "box": L}


def _as_snapshot(s):
    return load(s) if isinstance(s, (str, bytes)) or hasattr(s, "__fspath__") else s


# ---------------------------------------------------------------- contacts and rattlers
def _pairs_brute(pos, rad, L, rows):
    """Overlapping pairs (i, j) with i in `rows` and j any other particle (minimum image)."""
    out_i, out_j = [], []
    n = len(rad)
    block = max(1, int(2e6 // max(n, 1)))   # ~50 MB of differences at a time
    for start in range(0, len(rows), block):
        ii = rows[start:start + block]
        d = pos[None, :, :] - pos[ii, None, :]
        d -= L * np.round(d / L)
        dist2 = np.einsum("abk,abk->ab", d, d)
        cut = rad[ii, None] + rad[None, :]
        hit = dist2 < cut * cut
        hit[np.arange(len(ii)), ii] = False
        a, b = np.nonzero(hit)
        out_i.append(ii[a])
        out_j.append(np.arange(n)[b])
    if not out_i:
        return np.zeros(0, int), np.zeros(0, int)
    return np.concatenate(out_i), np.concatenate(out_j)


def _pairs_cells(pos, rad, L, idx, cutoff):
    """Overlapping pairs among the particles `idx` (each radius <= cutoff/2), cell list with
    cells >= cutoff, 27 neighbour cells, minimum image. Returns (i, j) with i < j."""
    nc = np.maximum(np.floor(L / cutoff).astype(int), 1)
    if np.any(nc < 3):
        i, j = _pairs_brute(pos, rad, L, idx)
        keep = np.isin(j, idx) & (i < j)
        return i[keep], j[keep]
    p = pos[idx]
    c3 = np.minimum((p / (L / nc)).astype(int), nc - 1)
    cell = (c3[:, 0] * nc[1] + c3[:, 1]) * nc[2] + c3[:, 2]
    order = np.argsort(cell, kind="stable")
    cell_sorted = cell[order]
    ncell = int(np.prod(nc))
    start = np.searchsorted(cell_sorted, np.arange(ncell), side="left")
    end = np.searchsorted(cell_sorted, np.arange(ncell), side="right")
    out_i, out_j = [], []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                nb = np.mod(c3 + np.array([dx, dy, dz]), nc)
                ncl = (nb[:, 0] * nc[1] + nb[:, 1]) * nc[2] + nb[:, 2]
                s, e = start[ncl], end[ncl]
                cnt = e - s
                if cnt.sum() == 0:
                    continue
                a = np.repeat(np.arange(len(idx)), cnt)
                offs = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
                b = order[np.repeat(s, cnt) + offs]
                keep = a < b
                a, b = a[keep], b[keep]
                d = p[b] - p[a]
                d -= L * np.round(d / L)
                r = rad[idx[a]] + rad[idx[b]]
                hit = np.einsum("ij,ij->i", d, d) < r * r
                out_i.append(idx[a[hit]])
                out_j.append(idx[b[hit]])
    if not out_i:
        return np.zeros(0, int), np.zeros(0, int)
    i, j = np.concatenate(out_i), np.concatenate(out_j)
    # a pair can be found through two offsets only when nc < 3 (handled above)
    key = np.unique(np.minimum(i, j) * len(rad) + np.maximum(i, j))
    return key // len(rad), key % len(rad)


def contacts(snap):
    """All overlapping pairs (i < j) of a snapshot: particles larger than the fines are
    checked against all (blocked brute force), the fines among themselves by a cell list."""
    s = _as_snapshot(snap)
    pos, rad, L = s["position"], s["radius"], s["box"]
    n = len(rad)
    small_r = rad[s["species"] != 0].max() if np.any(s["species"] != 0) else rad.max()
    cutoff = 2 * small_r
    large = np.nonzero(rad > small_r * (1 + 1e-12))[0]
    small = np.nonzero(rad <= small_r * (1 + 1e-12))[0]
    ii, jj = [], []
    if len(large):
        a, b = _pairs_brute(pos, rad, L, large)
        ii.append(a)
        jj.append(b)
    if len(small) > 1:
        a, b = _pairs_cells(pos, rad, L, small, cutoff)
        ii.append(a)
        jj.append(b)
    if not ii:
        return np.zeros((0, 2), int)
    i, j = np.concatenate(ii), np.concatenate(jj)
    key = np.unique(np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j))
    return np.stack([key // n, key % n], axis=1)


def rattler_mask(snap, min_contacts=4, pairs=None):
    """True for the non-rattlers: iterative removal of particles with < min_contacts
    contacts among the remaining ones (the paper's 'mechanically stable' set)."""
    s = _as_snapshot(snap)
    n = len(s["radius"])
    pr = contacts(s) if pairs is None else pairs
    alive = np.ones(n, bool)
    while True:
        both = alive[pr[:, 0]] & alive[pr[:, 1]]
        c = np.bincount(pr[both, 0], minlength=n) + np.bincount(pr[both, 1], minlength=n)
        drop = alive & (c < min_contacts)
        if not drop.any():
            return alive
        alive &= ~drop


def non_rattlers_from_json(path, n):
    with open(path) as f:
        text = f.read().strip().splitlines()
    j = json.loads(text[-1]) if text and text[-1].startswith("{") else json.loads("\n".join(text))
    m = np.asarray(j["non_rattler"], dtype=bool)
    if len(m) != n:
        raise ValueError(f"{path}: non_rattler has {len(m)} entries, the snapshot {n}")
    return m


# ---------------------------------------------------------------- the ray-cast
def _rotation(azimuth_deg, elevation_deg):
    """World -> view: turn by the azimuth about z, tilt by the elevation about x (the camera
    above the box looking down), then (x, z, -y): screen right, screen up, towards the viewer."""
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, math.cos(e), -math.sin(e)], [0, math.sin(e), math.cos(e)]])
    view = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    return view @ rx @ rz


def render(snap, fines_only=False, mask=None, size=700, azimuth=35.0, elevation=25.0,
           background=(1.0, 1.0, 1.0), box=True, analysis=None, show_rattlers=True):
    """RGB image (size x size x 3, floats in [0, 1]) of the packing.

    mask: which particles to draw (default all; with fines_only the non-rattler B).
    show_rattlers: with fines_only False, rattlers are drawn too (the paper's Fig. 2)."""
    s = _as_snapshot(snap)
    pos, rad, sp, L = s["position"], s["radius"], s["species"], s["box"]
    n = len(rad)
    if mask is None:
        if fines_only:
            nr = non_rattlers_from_json(analysis, n) if analysis else rattler_mask(s)
            mask = nr & (sp != 0)
        else:
            mask = np.ones(n, bool)
    R = _rotation(azimuth, elevation)
    centre = L / 2
    q = (pos - centre) @ R.T                       # view coordinates, z towards the viewer
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float) * L
    cq = (corners - centre) @ R.T
    half = 1.04 * max(np.abs(cq[:, 0]).max(), np.abs(cq[:, 1]).max())
    scale = (size / 2) / half                      # pixels per metre
    img = np.empty((size, size, 3))
    img[:] = background
    zbuf = np.full((size, size), -np.inf)
    light = np.array([-0.45, 0.55, 0.70])
    light /= np.linalg.norm(light)
    half_vec = light + np.array([0, 0, 1.0])
    half_vec /= np.linalg.norm(half_vec)
    idx = np.nonzero(mask)[0]
    # spheres of one pixel radius share one stamp
    stamps = {}
    for i in idx:
        rp = rad[i] * scale
        key = int(round(rp * 4))
        if key not in stamps:
            rr = max(key / 4, 0.5)
            m = int(math.ceil(rr))
            yy, xx = np.mgrid[-m:m + 1, -m:m + 1].astype(float)
            d2 = (xx * xx + yy * yy) / (rr * rr)
            inside = d2 <= 1.0
            nz = np.sqrt(np.clip(1 - d2, 0, 1))
            nrm = np.stack([xx / rr, -yy / rr, nz], axis=-1)
            diff = np.clip(nrm @ light, 0, 1)
            spec = np.clip(nrm @ half_vec, 0, 1) ** 40
            stamps[key] = (m, inside, nz, diff, spec)
        m, inside, nz, diff, spec = stamps[key]
        cx = (q[i, 0] * scale) + size / 2
        cy = size / 2 - (q[i, 1] * scale)
        x0, y0 = int(round(cx)) - m, int(round(cy)) - m
        x1, y1 = x0 + 2 * m + 1, y0 + 2 * m + 1
        if x1 <= 0 or y1 <= 0 or x0 >= size or y0 >= size:
            continue
        sx0, sy0 = max(0, -x0), max(0, -y0)
        sx1, sy1 = (2 * m + 1) - max(0, x1 - size), (2 * m + 1) - max(0, y1 - size)
        X0, Y0, X1, Y1 = max(x0, 0), max(y0, 0), min(x1, size), min(y1, size)
        depth = q[i, 2] + nz[sy0:sy1, sx0:sx1] * rad[i]
        ins = inside[sy0:sy1, sx0:sx1]
        zb = zbuf[Y0:Y1, X0:X1]
        upd = ins & (depth > zb)
        if not upd.any():
            continue
        zb[upd] = depth[upd]
        dd, ss = diff[sy0:sy1, sx0:sx1][upd], spec[sy0:sy1, sx0:sx1][upd]
        if sp[i] == 0:      # A: white, matte
            shade = 0.30 + 0.72 * dd
            col = np.clip(shade, 0, 1)[:, None] * np.array([1.0, 1.0, 1.0])
            rim = nz[sy0:sy1, sx0:sx1][upd]
            col *= (0.55 + 0.45 * rim)[:, None]
        else:               # B: black, glossy
            shade = 0.06 + 0.22 * dd + 0.75 * ss
            col = np.clip(shade, 0, 1)[:, None] * np.array([1.0, 1.0, 1.0])
        img[Y0:Y1, X0:X1][upd] = col
    if box:
        edges = [(a, b) for a in range(8) for b in range(a + 1, 8)
                 if np.sum(np.abs(corners[a] - corners[b]) > 0) == 1]
        for a, b in edges:
            t = np.linspace(0, 1, 4 * size)[:, None]
            pts = cq[a] * (1 - t) + cq[b] * t
            px = np.round(pts[:, 0] * scale + size / 2).astype(int)
            py = np.round(size / 2 - pts[:, 1] * scale).astype(int)
            ok = (px >= 0) & (px < size) & (py >= 0) & (py < size)
            px, py, pz = px[ok], py[ok], pts[ok, 2]
            front = pz >= zbuf[py, px]
            img[py[front], px[front]] = (0.2, 0.2, 0.2)
            img[py[~front], px[~front]] = np.minimum(img[py[~front], px[~front]], 0.85 * np.array(background))
    return img


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("snapshot")
    ap.add_argument("out")
    ap.add_argument("--fines-only", action="store_true", help="only the non-rattler fines (Fig. 3)")
    ap.add_argument("--analysis", help="JSON of `granmix analyze SNAP --per-particle` for the rattlers")
    ap.add_argument("--size", type=int, default=700, help="image edge in pixels")
    ap.add_argument("--azimuth", type=float, default=35.0)
    ap.add_argument("--elevation", type=float, default=25.0)
    ap.add_argument("--title", default=None, help="caption drawn at the top")
    a = ap.parse_args(argv)
    s = load(a.snapshot)
    mask = None
    if a.fines_only:
        nr = non_rattlers_from_json(a.analysis, len(s["radius"])) if a.analysis else rattler_mask(s)
        mask = nr & (s["species"] != 0)
    img = render(s, fines_only=a.fines_only, mask=mask, size=a.size, azimuth=a.azimuth,
                 elevation=a.elevation)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if a.title:
        fig = plt.figure(figsize=(a.size / 100, a.size / 100 + 0.3), dpi=100)
        ax = fig.add_axes([0, 0, 1, a.size / (a.size + 30)])
        ax.imshow(img)
        ax.axis("off")
        fig.text(0.5, 0.985, a.title, ha="center", va="top", fontsize=9)
        fig.savefig(a.out, dpi=100)
    else:
        plt.imsave(a.out, np.clip(img, 0, 1))
    n_shown = int(mask.sum()) if mask is not None else len(s["radius"])
    print(json.dumps({"out": a.out, "particles": int(len(s["radius"])), "shown": n_shown}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
