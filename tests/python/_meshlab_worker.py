"""Child-process worker: one MeshLab (pymeshlab) curvature filter on one mesh.

Run by ``_meshes.meshlab_mean_curvature`` as ``python _meshlab_worker.py V.npy F.npy METHOD OUT.npy``,
because some MeshLab filters abort the whole interpreter (double free) on input they dislike; a
crash here is a non-zero exit code for the parent, not a dead test run.

METHOD is ``quadric`` (Quadric Fitting, principal-directions filter, quality = mean curvature) or
``meyer`` (discrete mean curvature, Meyer et al.). Writes the per-vertex values (in the input's
vertex order: autoclean is off so no vertex is removed or reordered) to OUT.npy and prints the
filter's wall time in seconds as JSON on stdout.
"""

import json
import sys
import time

import numpy as np
import pymeshlab


def main() -> None:
    v_path, f_path, method, out_path = sys.argv[1:5]
    V = np.load(v_path).astype(np.float64)
    F = np.load(f_path).astype(np.int32)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=V, face_matrix=F))
    start = time.perf_counter()
    if method == "quadric":
        ms.compute_curvature_principal_directions_per_vertex(
            method="Quadric Fitting", curvcolormethod="Mean Curvature", autoclean=False
        )
    elif method == "meyer":
        ms.compute_scalar_by_discrete_curvature_per_vertex(curvaturetype="Mean Curvature")
    else:
        raise SystemExit(f"unknown method {method!r}")
    seconds = time.perf_counter() - start
    values = ms.current_mesh().vertex_scalar_array()
    if values.shape[0] != V.shape[0]:
        raise SystemExit(f"MeshLab returned {values.shape[0]} values for {V.shape[0]} vertices")
    np.save(out_path, values.astype(np.float64))
    print(json.dumps({"seconds": seconds}))


if __name__ == "__main__":
    main()
