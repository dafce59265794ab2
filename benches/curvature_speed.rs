//! Curvature speed benchmark (in progress).
fn main() {}
