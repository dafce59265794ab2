"""Quadric edge-collapse decimation (Garland and Heckbert 1997) with pymeshlab, for the
invariance rows of `curvbake-bench invariance`.

Usage: quadric_decimate.py IN.obj OUT_PREFIX FACTOR...
Writes OUT_PREFIX-<FACTOR>.obj, each with ~1/FACTOR of IN's faces, decimated from IN
(MeshLab's filter with optimal placement, normal and topology preservation, quality
threshold 0.3). Positions and faces only.
"""

import sys

import pymeshlab


def main() -> None:
    src, prefix, factors = sys.argv[1], sys.argv[2], [int(f) for f in sys.argv[3:]]
    for f in factors:
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(src)
        faces = ms.current_mesh().face_number()
        ms.meshing_decimation_quadric_edge_collapse(
            targetfacenum=max(4, faces // f),
            qualitythr=0.3,
            optimalplacement=True,
            preservenormal=True,
            preservetopology=True,
        )
        ms.save_current_mesh(
            f"{prefix}-{f}.obj",
            save_vertex_normal=False,
            save_vertex_color=False,
            save_textures=False,
            save_wedge_texcoord=False,
            save_wedge_normal=False,
        )


if __name__ == "__main__":
    main()
