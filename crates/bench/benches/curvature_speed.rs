//! Curvature speed benchmark: geodesic spheres of ~10k, ~100k and ~1M vertices, quadric
//! 2-ring (the `fast` preset), `balanced`, `accurate` and cotan (each the whole `estimate`,
//! topology included), and the stages alone: `topology` (`Topology::build`), `weld` (the exact
//! weld of the sphere as it is, like a bake of the bench GLBs: nothing merges) and `weld-split`
//! (every 16th triangle given its own corners, which the weld merges back); median wall time of
//! repeats, the rayon thread count, and the extra memory per vertex.
//!
//! Memory is measured with a counting global allocator (this binary only): the peak of live
//! heap bytes during `estimate` minus the live bytes before it (mesh excluded), divided by
//! the vertex count. `cpu_s` is the mean process CPU time per run (all threads; for the weld rows
//! it includes copying the input, which the wall times leave out). Run:
//! `cargo bench -p curvbake-bench --bench curvature_speed [-- --quick] [--only cotan,topology]`.

use curvbake::curvature::{estimate, Inputs, Options, Preset};
use curvbake::mesh::shapes::geodesic_sphere;
use curvbake::mesh::topology::Topology;
use curvbake::mesh::weld::weld_owned;
use curvbake::mesh::TriMesh;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Relaxed) + l.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        // Forward to calloc so zeroed pages stay lazy, as without the counter.
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Relaxed) + l.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                let now = LIVE.fetch_add(new - l.size(), Relaxed) + new - l.size();
                PEAK.fetch_max(now, Relaxed);
            } else {
                LIVE.fetch_sub(l.size() - new, Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Process CPU time (user + system, all threads) in seconds from /proc/self/stat (Linux);
/// 0 elsewhere. Reported beside wall time because the machine may be shared: on an idle
/// machine wall ~= cpu / threads.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0 // USER_HZ is 100 on Linux
}

/// What one bench row times.
enum Job {
    Estimate(Options),
    Topology,
    /// The exact weld; `true`: of the split copy.
    Weld(bool),
}

/// A weld's input: positions and triangles.
type Arrays = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The sphere with every 16th triangle given its own copies of its corners (seam-like splits
/// the exact weld has to merge back).
fn split(mesh: &TriMesh) -> Arrays {
    let mut p = mesh.positions.clone();
    let mut t = mesh.triangles.clone();
    for tri in t.iter_mut().step_by(16) {
        for i in tri.iter_mut() {
            p.push(p[*i as usize]);
            *i = (p.len() - 1) as u32;
        }
    }
    (p, t)
}

/// Runs `job` once (`input`: the weld's arrays, copied before the clock starts); returns the
/// vertex count it produced (a check that it ran).
fn run(job: &Job, mesh: &TriMesh, input: Option<Arrays>) -> usize {
    match (job, input) {
        (Job::Estimate(opts), _) => estimate(mesh, opts, Inputs::default())
            .expect("valid mesh")
            .curvature
            .mean
            .len(),
        (Job::Topology, _) => Topology::build(mesh).expect("valid mesh").vertex_count(),
        (Job::Weld(_), Some((p, t))) => weld_owned(p, t, 0.0)
            .expect("valid mesh")
            .mesh
            .positions
            .len(),
        (Job::Weld(_), None) => unreachable!("the weld rows get their input"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let only: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.split(',').map(str::to_string).collect());
    let threads = rayon::current_num_threads();
    println!("curvature_speed: rayon threads = {threads}");
    println!(
        "{:>9} {:>10} {:>10} {:>10} {:>10} {:>11} {:>9}",
        "vertices", "setting", "median_s", "min_s", "cpu_s", "us/vertex", "B/vertex"
    );
    let freqs: &[u32] = if quick { &[32, 100] } else { &[32, 100, 316] };
    let cotan = Options::cotan();
    let mut settings: Vec<(&str, Job)> = vec![
        ("fast", Job::Estimate(Preset::Fast.options())),
        ("cotan", Job::Estimate(cotan)),
        ("balanced", Job::Estimate(Preset::Balanced.options())),
        ("accurate", Job::Estimate(Preset::Accurate.options())),
        ("topology", Job::Topology),
        ("weld", Job::Weld(false)),
        ("weld-split", Job::Weld(true)),
    ];
    if let Some(only) = &only {
        settings.retain(|(name, _)| only.iter().any(|o| o == name));
    }
    for &f in freqs {
        let s = geodesic_sphere(f, 1.0);
        let n = s.mesh.positions.len();
        let wants = |split| {
            settings
                .iter()
                .any(|(_, j)| matches!(j, Job::Weld(s) if *s == split))
        };
        let whole = if wants(false) {
            (s.mesh.positions.clone(), s.mesh.triangles.clone())
        } else {
            Default::default()
        };
        let split = if wants(true) {
            split(&s.mesh)
        } else {
            Default::default()
        };
        for (name, job) in &settings {
            let repeats = if n > 500_000 { 5 } else { 9 };
            let mut times = Vec::new();
            let mut extra = 0usize;
            let cpu0 = cpu_seconds();
            for _ in 0..repeats {
                let input = match job {
                    Job::Weld(false) => Some(whole.clone()),
                    Job::Weld(true) => Some(split.clone()),
                    _ => None,
                };
                let base = LIVE.load(Relaxed);
                PEAK.store(base, Relaxed);
                let t0 = Instant::now();
                let got = run(job, &s.mesh, input);
                times.push(t0.elapsed().as_secs_f64());
                extra = extra.max(PEAK.load(Relaxed) - base);
                assert_eq!(got, n);
            }
            let cpu = (cpu_seconds() - cpu0) / repeats as f64;
            times.sort_by(|a, b| a.total_cmp(b));
            let med = times[times.len() / 2];
            println!(
                "{:>9} {:>10} {:>10.4} {:>10.4} {:>10.3} {:>11.3} {:>9.0}",
                n,
                name,
                med,
                times[0],
                cpu,
                med / n as f64 * 1e6,
                extra as f64 / n as f64
            );
        }
    }
}
