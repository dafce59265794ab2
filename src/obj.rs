//! OBJ loading (tobj) with n-gons triangulated by constrained Delaunay (spade).
