//! bench/README.md is what `curvbake-bench readme` writes from bench/results: a result edited
//! or added without regenerating the page fails here.

#[test]
fn bench_readme_is_generated_from_the_results() {
    let root = curvbake_bench::workspace();
    let want = curvbake_bench::readme::generate(&root.join("bench/results")).unwrap();
    let have = std::fs::read_to_string(root.join("bench/README.md")).unwrap();
    assert!(
        have == want,
        "bench/README.md is stale: run `cargo run -p curvbake-bench --release -- readme` \
         (first differing line {})",
        have.lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .map_or(have.lines().count().min(want.lines().count()) + 1, |i| i
                + 1)
    );
}
