#!/usr/bin/python3
"""Wavelength of the normal errors on a mesh's top face (issue 5 diagnosis, README Surface).

    tools/eval/scripts/top_face_tilt.py MESH.ply [MESH.ply ...]

MESH: a binary little-endian PLY as `pong surface extract` writes it (float x, y, z; uchar-int faces),
in metres, z up, of an object with a flat top face (the Rubik's cube). The top face: faces whose
centroid lies within 3 mm of the highest vertex and whose normal points up (n_z > 0.5), keeping the
inner 70% of its x and y extent (away from the edges and bevels). Prints the median tilt of the face
normals from +z, then the median tilt of the area-weighted mean normal over square patches of 0.5-8 mm:
bumps shorter than a patch average out inside it, so the patch size at which the tilt drops is the
bumps' wavelength. Real grooves (the cube's cubie gaps) count as tilt too: compare against the truth's
mesh (`pong surface extract rubiks_cube`), or read the tilt of the larger patches.
"""
import sys

import numpy as np


def read_ply(path):
    b = open(path, "rb").read()
    i = b.index(b"end_header\n") + len(b"end_header\n")
    header = b[:i].decode().split("\n")
    nv = int(next(l for l in header if l.startswith("element vertex")).split()[-1])
    nf = int(next(l for l in header if l.startswith("element face")).split()[-1])
    v = np.frombuffer(b[i:i + 12 * nv], dtype="<f4").reshape(nv, 3).astype(float)
    f = np.frombuffer(b[i + 12 * nv:i + 12 * nv + 13 * nf], dtype=np.dtype([("n", "u1"), ("i", "<i4", 3)]))
    if np.any(f["n"] != 3):
        sys.exit(f"{path}: only triangle faces are supported")
    return v, f["i"]


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for path in sys.argv[1:]:
        v, f = read_ply(path)
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        n = np.cross(b - a, c - a)
        area = np.linalg.norm(n, axis=1) / 2
        n /= np.maximum(np.linalg.norm(n, axis=1), 1e-30)[:, None]
        cen = (a + b + c) / 3
        top = (cen[:, 2] > v[:, 2].max() - 0.003) & (n[:, 2] > 0.5)
        if not top.any():
            sys.exit(f"{path}: no upward faces near the top")
        keep = top.copy()
        for axis in (0, 1):
            lo, hi = np.percentile(cen[top, axis], [2, 98])
            keep &= (cen[:, axis] > lo + 0.15 * (hi - lo)) & (cen[:, axis] < hi - 0.15 * (hi - lo))
        ci, ni, ai = cen[keep], n[keep], area[keep]
        tilt = np.degrees(np.arccos(np.clip(ni[:, 2], -1, 1)))
        print(f"{path}: {keep.sum()} top-face triangles, median face tilt {np.median(tilt):.1f} deg")
        for patch_mm in (0.5, 1, 2, 4, 8):
            key = np.floor(ci[:, :2] / (patch_mm * 1e-3)).astype(int)
            _, inv = np.unique(key, axis=0, return_inverse=True)
            inv = inv.ravel()
            s = np.zeros((inv.max() + 1, 3))
            np.add.at(s, inv, ni * ai[:, None])
            s /= np.linalg.norm(s, axis=1)[:, None]
            t = np.degrees(np.arccos(np.clip(s[:, 2], -1, 1)))
            print(f"  patch {patch_mm:g} mm: median tilt of the mean normal {np.median(t):.1f} deg ({len(t)} patches)")


if __name__ == "__main__":
    main()
