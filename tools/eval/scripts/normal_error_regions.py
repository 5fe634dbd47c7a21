#!/usr/bin/python3
"""Where a reconstructed mesh's normal error is (issue 5 diagnosis, README Surface, "Session 14").

    tools/eval/scripts/normal_error_regions.py MESH.ply TRUTH.ply [SAMPLES]

MESH, TRUTH: binary little-endian PLYs as `pong surface extract` writes them (float x, y, z;
uchar-int faces), in metres, z up, the table at z = 0 (a synthetic capture's object frame). TRUTH is
a fine copy of the true object (the evaluation's `objects/<o>/truth/mesh.ply`, 20k triangles). SAMPLES
(default 3000, seed 0) face centroids of MESH are drawn by area; each takes the normal of the truth face
with the nearest centroid (an estimate of `pong surface compare`'s closest-point normal, within a few
tenths of a degree on these meshes). Prints the median angle overall; on flat truth (normals within
5 deg over 2 mm) and the rest; on up-, down- and side-facing truth; and how far the faces of MESH within
0.5 mm of the table tilt from -z, by distance to the edge of that footprint.
"""
import sys

import numpy as np

from top_face_tilt import read_ply


def faces(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    area2 = np.linalg.norm(n, axis=1)
    return (a + b + c) / 3, n / area2[:, None], area2 / 2


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    mc, mn, ma = faces(*read_ply(sys.argv[1]))
    tc, tn, _ = faces(*read_ply(sys.argv[2]))
    samples = int(sys.argv[3]) if len(sys.argv) == 4 else 3000
    pick = np.random.default_rng(0).choice(len(mc), samples, p=ma / ma.sum())
    p, n = mc[pick], mn[pick]
    err, var, tnz = np.zeros(samples), np.zeros(samples), np.zeros(samples)
    for s in range(0, samples, 200):
        d2 = ((p[s:s + 200, None, :] - tc[None, :, :]) ** 2).sum(-1)
        j = d2.argmin(1)
        err[s:s + 200] = np.degrees(np.arccos(np.clip((n[s:s + 200] * tn[j]).sum(1), -1, 1)))
        tnz[s:s + 200] = tn[j, 2]
        for k, jj in enumerate(j):
            near = ((tc - tc[jj]) ** 2).sum(1) < 0.002 ** 2
            var[s + k] = np.degrees(np.arccos(np.clip((tn[near] @ tn[jj]).min(), -1, 1)))
    flat = var < 5
    print(f"median normal error {np.median(err):.2f} deg (mean {err.mean():.2f}) over {samples} samples")
    print(f"  flat truth: {100 * flat.mean():.0f}% of the area, median {np.median(err[flat]):.2f}; "
          f"the rest {np.median(err[~flat]):.2f}")
    for label, m in (("up (n_z > 0.7)", tnz > 0.7), ("down (n_z < -0.7)", tnz < -0.7), ("side", abs(tnz) <= 0.7)):
        if m.any():
            print(f"  truth facing {label:18s} {100 * m.mean():3.0f}% of the area, median {np.median(err[m]):.2f}")
    low = mc[:, 2] < 0.0005
    if low.any():
        tilt = np.degrees(np.arccos(np.clip(-mn[low, 2], -1, 1)))
        xy = mc[low, :2]
        edge = np.minimum(xy - xy.min(0), xy.max(0) - xy).min(1)
        print(f"  mesh faces within 0.5 mm of the table: {ma[low].sum() * 1e4:.1f} cm^2, tilt from -z median "
              f"{np.median(tilt):.2f} deg; z p05 / p95 {1e3 * np.percentile(mc[low, 2], 5):.2f} / "
              f"{1e3 * np.percentile(mc[low, 2], 95):.2f} mm")
        for lo, hi in ((0, 1e-3), (1e-3, 3e-3), (3e-3, 6e-3), (6e-3, 1.0)):
            m = (edge >= lo) & (edge < hi)
            if m.any():
                print(f"    {1e3 * lo:.0f}-{min(1e3 * hi, 99):.0f} mm from the footprint's edge: "
                      f"{100 * ma[low][m].sum() / ma[low].sum():4.1f}% of it, tilt median {np.median(tilt[m]):.2f} deg")


if __name__ == "__main__":
    main()
