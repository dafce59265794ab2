"""Child-process worker: MeshLab (pymeshlab) curvature filters on one mesh.

Run by ``_meshes.meshlab_curvatures`` as
``python _meshlab_worker.py V.npy F.npy OUT_DIR REPEATS METHOD [METHOD ...]``,
because some MeshLab filters abort the whole interpreter (double free) on input they dislike; a
crash here is a non-zero exit code for the parent, not a dead test run.

METHOD is ``quadric`` (Quadric Fitting, principal-directions filter, quality = mean curvature) or
``meyer`` (discrete mean curvature, Meyer et al.). For each method the filter runs REPEATS times,
each on a fresh copy of the mesh; only the filter call is timed. Writes the per-vertex values (in
the input's vertex order: autoclean is off so no vertex is removed or reordered) to
OUT_DIR/METHOD.npy and prints {method: [seconds per run]} as JSON on stdout.
"""

import json
import os
import sys
import time

import numpy as np
import pymeshlab


def run_filter(ms: pymeshlab.MeshSet, method: str) -> None:
    if method == "quadric":
        ms.compute_curvature_principal_directions_per_vertex(
            method="Quadric Fitting", curvcolormethod="Mean Curvature", autoclean=False
        )
    elif method == "meyer":
        ms.compute_scalar_by_discrete_curvature_per_vertex(curvaturetype="Mean Curvature")
    else:
        raise SystemExit(f"unknown method {method!r}")


def main() -> None:
    v_path, f_path, out_dir, repeats = sys.argv[1:5]
    methods = sys.argv[5:]
    V = np.load(v_path).astype(np.float64)
    F = np.load(f_path).astype(np.int32)
    timings = {}
    for method in methods:
        timings[method] = []
        for _ in range(max(1, int(repeats))):
            ms = pymeshlab.MeshSet()
            ms.add_mesh(pymeshlab.Mesh(vertex_matrix=V, face_matrix=F))
            start = time.perf_counter()
            run_filter(ms, method)
            timings[method].append(time.perf_counter() - start)
        values = ms.current_mesh().vertex_scalar_array()
        if values.shape[0] != V.shape[0]:
            raise SystemExit(f"MeshLab {method} returned {values.shape[0]} values for {V.shape[0]} vertices")
        np.save(os.path.join(out_dir, f"{method}.npy"), values.astype(np.float64))
    print(json.dumps(timings))


if __name__ == "__main__":
    main()
