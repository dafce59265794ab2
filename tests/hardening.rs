//! Each attack on the Safety promises, reproduced through the real binary. Every case here
//! failed (or hung) on the code before its fix.
//!
//! `CURVBAKE_TEST_BIN=/path/to/other/curvbake` runs the cases against another build (e.g. the
//! base of a change, to see them fail).

mod common;

use common::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> String {
    std::env::var("CURVBAKE_TEST_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_curvbake").into())
}

/// Runs the binary with a deadline (its output drained meanwhile); `None` when it had to be
/// killed. The duration returned is the child's work: the smaller of its wall time and its CPU
/// time (user + system, every thread), so that neither other processes on a loaded machine
/// (wall) nor the child's own threads (CPU) inflate it; a quadratic path inflates both.
fn run_limited(args: &[&str], limit: Duration) -> (Option<Output>, Duration) {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    let start = Instant::now();
    // Reaped by `wait4` below (which also gives the CPU time), not by `Child::wait`.
    #[allow(clippy::zombie_processes)]
    let mut child = Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run curvbake");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let pid = child.id() as libc::pid_t;
    let reap = |flags: libc::c_int| {
        let (mut raw, mut usage) = (0, unsafe { std::mem::zeroed::<libc::rusage>() });
        // SAFETY: plain out-parameters; `pid` is our own unreaped child.
        let r = unsafe { libc::wait4(pid, &mut raw, flags, &mut usage) };
        assert!(r >= 0, "wait4 failed");
        let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
        (r == pid).then(|| {
            (
                std::process::ExitStatus::from_raw(raw),
                tv(usage.ru_utime) + tv(usage.ru_stime),
            )
        })
    };
    let reaped = loop {
        if let Some(done) = reap(libc::WNOHANG) {
            break Some(done);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            reap(0);
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let wall = start.elapsed();
    let t = reaped.map_or(wall, |(_, cpu)| wall.min(cpu));
    let status = reaped.map(|(st, _)| st);
    let (stdout, stderr) = (out.join().unwrap(), err.join().unwrap());
    (
        status.map(|status| Output {
            status,
            stdout,
            stderr,
        }),
        t,
    )
}

fn run(args: &[&str]) -> Output {
    let (o, t) = run_limited(args, Duration::from_secs(60));
    o.unwrap_or_else(|| panic!("curvbake {args:?} did not finish in {t:?}"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Asserts a one-line exit-1 error containing every needle; returns it.
fn fails(o: &Output, needles: &[&str]) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "expected exit 1, stderr: {e}");
    assert_eq!(e.lines().count(), 1, "one-line error expected:\n{e}");
    assert!(e.starts_with("curvbake: error: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "error must contain '{n}': {e}");
    }
    e
}

/// File names in `dir` (sorted).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn sphere() -> Builder {
    seam_split_sphere(false)
}

// ---- 1. --report -------------------------------------------------------------------------

#[test]
fn report_never_replaces_the_input_a_file_it_uses_or_the_output() {
    let dir = temp_dir("h8-report");
    let b = sphere();
    let input = dir.join("in.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join("out.glb");
    std::fs::write(dir.join("in.gltf"), b.gltf_external("in.bin")).unwrap();
    std::fs::write(dir.join("in.bin"), &b.bin).unwrap();
    std::os::unix::fs::symlink(&input, dir.join("link.json")).unwrap();
    std::fs::hard_link(&input, dir.join("hard.json")).unwrap();
    let spelled = format!("{}/./in.glb", s(&dir));
    for (inp, report, what) in [
        (&input, s(&input), "the input"),
        (&input, spelled.as_str(), "the input spelled differently"),
        (&input, s(&dir.join("link.json")), "a symlink to the input"),
        (
            &input,
            s(&dir.join("hard.json")),
            "a hard link to the input",
        ),
        (
            &dir.join("in.gltf"),
            s(&dir.join("in.bin")),
            "a file the input uses",
        ),
        (&input, s(&out), "the output"),
    ] {
        let o = run(&["bake", s(inp), "-o", s(&out), "--report", report]);
        fails(&o, &["--report"]);
        assert!(!out.exists(), "{what}: no output after a refused report");
        assert_eq!(
            std::fs::read(&input).unwrap(),
            b.glb(),
            "{what}: input intact"
        );
        assert_eq!(std::fs::read(dir.join("in.bin")).unwrap(), b.bin, "{what}");
    }
    // An existing output is not replaced by the report either.
    std::fs::write(&out, b"previous").unwrap();
    let o = run(&["bake", s(&input), "-o", s(&out), "--report", s(&out)]);
    fails(&o, &["--report", "same file"]);
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
}

// ---- 2. .gltf + .bin under concurrency ---------------------------------------------------------

/// Checks that `gltf` names a .bin that exists, has the declared length and holds the data
/// the JSON describes (the curvature accessor's values match its recorded range).
fn check_pair(gltf: &Path) -> Result<String, String> {
    let text = std::fs::read(gltf).map_err(|e| e.to_string())?;
    let j: Value = serde_json::from_slice(&text).map_err(|e| format!("json: {e}"))?;
    let uri = j["buffers"][0]["uri"].as_str().ok_or("no uri")?.to_string();
    let bin = std::fs::read(gltf.with_file_name(&uri)).map_err(|e| format!("{uri}: {e}"))?;
    if bin.len() as u64 != j["buffers"][0]["byteLength"].as_u64().unwrap() {
        return Err(format!("{uri}: {} bytes, byteLength differs", bin.len()));
    }
    let prim = &j["meshes"][0]["primitives"][0];
    let acc = prim["attributes"]["_CURVATURE"].as_u64().unwrap() as usize;
    let v = read_f32_accessor(&j, &bin, acc);
    let (lo, hi) = v
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let range = &prim["extras"]["curvbake"]["range"];
    let (rlo, rhi) = (
        range["min"].as_f64().unwrap(),
        range["max"].as_f64().unwrap(),
    );
    if (lo as f64 - rlo).abs() > 1e-5 * rlo.abs().max(1.0)
        || (hi as f64 - rhi).abs() > 1e-5 * rhi.abs().max(1.0)
    {
        return Err(format!(
            "{uri} holds [{lo}, {hi}], the .gltf records [{rlo}, {rhi}]: mismatched pair"
        ));
    }
    Ok(uri)
}

#[test]
fn concurrent_gltf_bakes_into_one_path_leave_a_consistent_pair() {
    let dir = temp_dir("h8-concurrent");
    let input = dir.join("in.glb");
    std::fs::write(&input, seam_split_sphere(true).glb()).unwrap();
    let out_dir = dir.join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let out = out_dir.join("o.gltf");
    let rounds = 12;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    // A reader checks every .gltf it can see while the bakes run. A bin may go once a newer
    // .gltf has replaced the one naming it (re-bakes remove superseded bins): a failure then
    // counts only if the .gltf the reader saw is still the one in place.
    let reader = {
        let (out, stop) = (out.clone(), stop.clone());
        std::thread::spawn(move || {
            let mut seen = 0;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                if let Ok(text) = std::fs::read(&out) {
                    if let Err(e) = check_pair(&out) {
                        let superseded = std::fs::read(&out).ok().as_ref() != Some(&text);
                        assert!(superseded, "{e}");
                        continue;
                    }
                    seen += 1;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            seen
        })
    };
    let start = Instant::now();
    for round in 0..rounds {
        let procs: Vec<_> = (0..8)
            .map(|k| {
                let smooth = ((k + round) % 8).to_string();
                Command::new(bin())
                    .args(["bake", s(&input), "-o", s(&out), "-q", "--smooth", &smooth])
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for p in procs {
            let o = p.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", stderr(&o));
        }
        let uri = check_pair(&out).unwrap_or_else(|e| panic!("round {round}: {e}"));
        assert!(
            uri.starts_with("o.") && uri.len() == "o.01234567.bin".len() && uri.ends_with(".bin"),
            "{uri}"
        );
        assert!(start.elapsed() < Duration::from_secs(120), "too slow");
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let seen = reader.join().expect("reader found no mismatched pair");
    assert!(seen > 0);
    // No temporary file is left, and the same bake gives the same .bin name (deterministic).
    assert!(
        names(&out_dir).iter().all(|n| !n.ends_with(".tmp")),
        "{:?}",
        names(&out_dir)
    );
    let a = run(&["bake", s(&input), "-o", s(&out), "-q", "--smooth", "3"]);
    assert!(a.status.success());
    let first = check_pair(&out).unwrap();
    let again = run(&["bake", s(&input), "-o", s(&out), "-q", "--smooth", "3"]);
    assert!(again.status.success());
    assert_eq!(check_pair(&out).unwrap(), first);
}

// ---- 3. temporary files ----------------------------------------------------------------------

#[test]
fn planted_symlinks_are_never_written_through() {
    let dir = temp_dir("h8-symlink");
    let b = sphere();
    let input = dir.join("in.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, b"precious").unwrap();
    // The old temporary name was `.out.glb.curvbake-<pid>.tmp`: plant it for the pids the
    // next children will likely get.
    let me = std::process::id();
    for pid in me..me + 3000 {
        let _ =
            std::os::unix::fs::symlink(&victim, dir.join(format!(".out.glb.curvbake-{pid}.tmp")));
        let _ = std::os::unix::fs::symlink(&input, dir.join(format!(".r.json.curvbake-{pid}.tmp")));
    }
    for _ in 0..3 {
        let o = run(&[
            "bake",
            s(&input),
            "-o",
            s(&dir.join("out.glb")),
            "-q",
            "--report",
            s(&dir.join("r.json")),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    assert_eq!(std::fs::read(&input).unwrap(), b.glb());
    // The output gets the permissions of any file the user creates (umask applied), not the
    // private mode of a temporary file.
    use std::os::unix::fs::PermissionsExt;
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    std::fs::write(dir.join("plain"), b"x").unwrap();
    assert_eq!(mode(&dir.join("out.glb")), mode(&dir.join("plain")));
    assert_eq!(mode(&dir.join("r.json")), mode(&dir.join("plain")));
    // An output path that is a symlink (not to the input) is replaced, never written through.
    let link = dir.join("link.glb");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let o = run(&["bake", s(&input), "-o", s(&link), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    assert!(std::fs::symlink_metadata(&link).unwrap().is_file());
    // A symlink to the input as the output is refused.
    let to_input = dir.join("to_input.glb");
    std::os::unix::fs::symlink(&input, &to_input).unwrap();
    fails(
        &run(&["bake", s(&input), "-o", s(&to_input)]),
        &["--overwrite-input"],
    );
    assert_eq!(std::fs::read(&input).unwrap(), b.glb());
}

// ---- 5. all or nothing -----------------------------------------------------------------------

/// An input folder with m.gltf, m.bin and an image, and an empty output folder.
fn gltf_with_image(name: &str, image_uri: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = temp_dir(name);
    let (src, dst) = (dir.join("src"), dir.join("dst"));
    std::fs::create_dir_all(src.join("tex")).unwrap();
    std::fs::create_dir_all(&dst).unwrap();
    let mut b = sphere();
    b.json["images"] = json!([{"uri": image_uri}]);
    std::fs::write(src.join("m.gltf"), b.gltf_external("m.bin")).unwrap();
    std::fs::write(src.join("m.bin"), &b.bin).unwrap();
    std::fs::write(src.join(image_uri), b"not really a png").unwrap();
    (src.join("m.gltf"), src, dst)
}

#[test]
fn a_failed_write_leaves_nothing_new_in_the_output_folder() {
    // (a) The report cannot be written (its path is a directory): no output either.
    let (input, _, dst) = gltf_with_image("h8-aon-a", "tex/a.png");
    std::fs::create_dir(dst.join("r.json")).unwrap();
    let o = run(&[
        "bake",
        s(&input),
        "-o",
        s(&dst.join("o.glb")),
        "--report",
        s(&dst.join("r.json")),
    ]);
    fails(&o, &["r.json"]);
    assert_eq!(names(&dst), vec!["r.json"]);
    // (b) .gltf output whose final step fails (its path is a directory): the .bin and the
    // copied image (and its folder) are removed again.
    let (input, _, dst) = gltf_with_image("h8-aon-b", "tex/a.png");
    std::fs::create_dir(dst.join("o.gltf")).unwrap();
    let o = run(&["bake", s(&input), "-o", s(&dst.join("o.gltf"))]);
    fails(&o, &["o.gltf"]);
    assert_eq!(names(&dst), vec!["o.gltf"]);
    assert!(names(&dst.join("o.gltf")).is_empty());
    // (c) An image URI named like the output would be copied onto it: refused up front.
    let (input, src, dst) = gltf_with_image("h8-aon-c", "out.glb");
    let o = run(&["bake", s(&input), "-o", s(&dst.join("out.glb"))]);
    fails(&o, &["image 0", "same file as the output"]);
    assert!(names(&dst).is_empty(), "{:?}", names(&dst));
    assert_eq!(
        std::fs::read(src.join("out.glb")).unwrap(),
        b"not really a png"
    );
    // (d) The same bake succeeds into a clean folder and copies the image.
    let (input, _, dst) = gltf_with_image("h8-aon-d", "tex/a.png");
    let o = run(&[
        "bake",
        s(&input),
        "-o",
        s(&dst.join("o.gltf")),
        "--report",
        s(&dst.join("r.json")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let n = names(&dst);
    assert_eq!(n.len(), 4, "{n:?}"); // o.gltf, o.<hash>.bin, r.json, tex/
    assert_eq!(
        std::fs::read(dst.join("tex/a.png")).unwrap(),
        b"not really a png"
    );
}

// ---- 6. symlinks out of the folder -----------------------------------------------------------------

#[test]
fn a_relative_uri_that_is_a_symlink_out_of_the_folder_is_refused() {
    let dir = temp_dir("h8-contain");
    let (a, secret) = (dir.join("a"), dir.join("secret"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&secret).unwrap();
    let b = sphere();
    std::fs::write(secret.join("m.bin"), &b.bin).unwrap();
    std::os::unix::fs::symlink(secret.join("m.bin"), a.join("m.bin")).unwrap();
    std::os::unix::fs::symlink(&secret, a.join("sub")).unwrap();
    std::fs::write(a.join("m.gltf"), b.gltf_external("m.bin")).unwrap();
    std::fs::write(a.join("n.gltf"), b.gltf_external("sub/m.bin")).unwrap();
    let out = dir.join("o.glb");
    for (input, uri) in [("m.gltf", "m.bin"), ("n.gltf", "sub/m.bin")] {
        for cmd in ["bake", "inspect"] {
            let inp = a.join(input);
            let o = if cmd == "bake" {
                run(&["bake", s(&inp), "-o", s(&out)])
            } else {
                run(&["inspect", s(&inp)])
            };
            fails(
                &o,
                &[s(&inp), "buffer 0", uri, "outside", "--allow-external-uris"],
            );
            assert!(!out.exists());
        }
        let o = run(&[
            "bake",
            s(&a.join(input)),
            "-o",
            s(&out),
            "--allow-external-uris",
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::remove_file(&out).unwrap();
    }
    // An image symlinked out of the folder is refused too (it would be copied beside a
    // .gltf output, leaking the file).
    let mut with_img = b.clone();
    with_img.json["images"] = json!([{"uri": "t.png"}]);
    std::fs::write(secret.join("t.png"), b"secret").unwrap();
    std::os::unix::fs::symlink(secret.join("t.png"), a.join("t.png")).unwrap();
    std::fs::write(a.join("i.glb"), with_img.glb()).unwrap();
    let o = run(&["bake", s(&a.join("i.glb")), "-o", s(&dir.join("o.gltf"))]);
    fails(&o, &["i.glb", "image 0", "t.png", "outside"]);
    assert_eq!(names(&dir), vec!["a", "secret"]);
}

// ---- 7. special files ------------------------------------------------------------------------

fn mkfifo(p: &Path) {
    let st = Command::new("mkfifo").arg(p).status().unwrap();
    assert!(st.success());
}

#[test]
fn fifos_devices_and_directories_are_refused_without_hanging() {
    let dir = temp_dir("h8-special");
    let b = sphere();
    let limit = Duration::from_secs(10);
    let out = dir.join("o.glb");
    // The input itself is a FIFO (bake and inspect).
    mkfifo(&dir.join("fifo.glb"));
    for args in [
        vec!["bake", s(&dir.join("fifo.glb")), "-o", s(&out)],
        vec!["inspect", s(&dir.join("fifo.glb"))],
    ] {
        let (o, t) = run_limited(&args, limit);
        let o = o.unwrap_or_else(|| panic!("{args:?} hung ({t:?})"));
        fails(&o, &["fifo.glb", "FIFO"]);
    }
    // A buffer that is a FIFO or a directory.
    mkfifo(&dir.join("m.bin"));
    std::fs::create_dir(dir.join("d.bin")).unwrap();
    std::fs::write(dir.join("m.gltf"), b.gltf_external("m.bin")).unwrap();
    std::fs::write(dir.join("d.gltf"), b.gltf_external("d.bin")).unwrap();
    for (input, what) in [("m.gltf", "FIFO"), ("d.gltf", "directory")] {
        let inp = dir.join(input);
        for args in [
            vec!["bake", s(&inp), "-o", s(&out)],
            vec!["inspect", s(&inp)],
        ] {
            let (o, t) = run_limited(&args, limit);
            let o = o.unwrap_or_else(|| panic!("{args:?} hung ({t:?})"));
            fails(&o, &[input, "buffer 0", what]);
        }
    }
    // An image that is /dev/zero (allowed out of the folder) copied beside a .gltf output:
    // refused before anything is read, naming the input and the URI.
    let mut with_img = b.clone();
    with_img.json["images"] = json!([{"uri": "z.png"}]);
    std::os::unix::fs::symlink("/dev/zero", dir.join("z.png")).unwrap();
    std::fs::write(dir.join("z.glb"), with_img.glb()).unwrap();
    let sub = dir.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let (zin, zout) = (dir.join("z.glb"), sub.join("o.gltf"));
    let args = ["bake", s(&zin), "-o", s(&zout), "--allow-external-uris"];
    let (o, t) = run_limited(&args, limit);
    let o = o.unwrap_or_else(|| panic!("/dev/zero image hung ({t:?})"));
    fails(&o, &["z.glb", "image 0", "z.png", "character device"]);
    assert!(names(&sub).is_empty(), "{:?}", names(&sub));
    // A directory as the input.
    std::fs::create_dir(dir.join("d.glb")).unwrap();
    fails(
        &run(&["inspect", s(&dir.join("d.glb"))]),
        &["d.glb", "directory"],
    );
}

// ---- 9. cost bounded by the bytes present -----------------------------------------------------

/// The time limit for the amplification cases: generous for a loaded 2-core machine, far
/// below the 24-25 s the quadratic paths took.
const AMPLIFICATION_LIMIT: Duration = Duration::from_secs(5);

fn timed_ok_or_clear(args: &[&str], case: &str) -> (Output, Duration) {
    let (o, t) = run_limited(args, Duration::from_secs(30));
    let o = o.unwrap_or_else(|| panic!("{case}: did not finish in 30 s"));
    assert!(
        t < AMPLIFICATION_LIMIT,
        "{case}: took {t:?} (limit {AMPLIFICATION_LIMIT:?})"
    );
    let code = o.status.code();
    assert!(
        code == Some(0) || code == Some(1),
        "{case}: {code:?}: {}",
        stderr(&o)
    );
    if code == Some(1) {
        assert_eq!(stderr(&o).lines().count(), 1, "{case}: {}", stderr(&o));
    }
    (o, t)
}

#[test]
fn primitives_sharing_one_accessor_cost_what_one_costs() {
    let dir = temp_dir("h8-shared");
    let (p, t) = uv_sphere(1.0, 24, 48, false);
    let mut b = Builder::new();
    let prim = b.tri_primitive(&p, &t);
    b.mesh("shared", vec![prim.clone(); 3000]);
    let glb = b.glb();
    assert!(glb.len() > 100_000 && glb.len() < 160_000, "{}", glb.len());
    let input = dir.join("in.glb");
    std::fs::write(&input, &glb).unwrap();
    let out = dir.join("o.glb");
    let (o, t) = timed_ok_or_clear(
        &["bake", s(&input), "-o", s(&out), "-q"],
        "3000 shared primitives",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    eprintln!(
        "3000 primitives sharing one accessor ({} bytes): {t:?}",
        glb.len()
    );
    // Every primitive points at the one curvature accessor.
    let j = read_json_any(&out);
    let prims = j["meshes"][0]["primitives"].as_array().unwrap();
    let first = &prims[0]["attributes"]["_CURVATURE"];
    assert!(prims
        .iter()
        .all(|q| &q["attributes"]["_CURVATURE"] == first));
    let (_, t) = timed_ok_or_clear(&["inspect", s(&out)], "inspect 3000 primitives");
    eprintln!("inspect of it: {t:?}");
    // A small mesh (its repeats fit the decode budget, so the old code baked 3000 stacked
    // copies), in one mesh and in 3000 meshes sharing the accessors.
    let (p, t) = uv_sphere(1.0, 6, 12, false);
    for per_mesh in [false, true] {
        let mut b = Builder::new();
        let prim = b.tri_primitive(&p, &t);
        if per_mesh {
            for _ in 0..3000 {
                b.mesh("m", vec![prim.clone()]);
            }
        } else {
            b.mesh("shared", vec![prim.clone(); 3000]);
        }
        std::fs::write(&input, b.glb()).unwrap();
        let case = format!("3000 repeats of a small primitive (per mesh: {per_mesh})");
        let (o, t) = timed_ok_or_clear(&["bake", s(&input), "-o", s(&out), "-q"], &case);
        assert!(o.status.success(), "{}", stderr(&o));
        eprintln!("{case}, {} bytes: {t:?}", b.glb().len());
        // The values are those of the single primitive.
        let j = read_json_any(&out);
        let v = read_f32_accessor(&j, &glb_bin(&out).unwrap(), 2);
        assert!(v.iter().all(|x| (0.8..1.6).contains(x)), "{v:?}");
    }
}

#[test]
fn inspect_is_bounded_by_the_bytes_present() {
    // 1.5 kB: 50 attributes naming an unbacked MAT4 accessor of 2^24 elements.
    let dir = temp_dir("h8-inspect");
    let mut b = sphere();
    let big = b.accessor(json!({"componentType": FLOAT, "count": 1 << 24, "type": "MAT4"}));
    for k in 0..50 {
        b.json["meshes"][0]["primitives"][0]["attributes"][format!("_M{k}")] = json!(big);
    }
    let input = dir.join("in.gltf");
    std::fs::write(&input, b.gltf_embedded()).unwrap();
    let (o, t) = timed_ok_or_clear(&["inspect", s(&input)], "inspect unbacked MAT4 x50");
    assert!(o.status.success(), "{}", stderr(&o));
    eprintln!("inspect, 50 attributes on an unbacked MAT4 of 2^24: {t:?}");
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.matches("MAT4").count(), 50, "{text}");
    // Many accessors aliasing one view are capped like the bake's decoding.
    let mut b = Builder::new();
    let (p, t) = uv_sphere(1.0, 200, 400, false);
    let prim = b.tri_primitive(&p, &t);
    let pos = b.json["accessors"][0].clone();
    let mut attrs = prim["attributes"].clone();
    for k in 0..1500 {
        attrs[format!("_A{k}")] = json!(b.accessor(pos.clone()));
    }
    b.mesh(
        "alias",
        vec![json!({"attributes": attrs, "indices": prim["indices"]})],
    );
    std::fs::write(&input, b.glb()).unwrap();
    let (o, t) = timed_ok_or_clear(&["inspect", s(&input)], "inspect 1500 aliased accessors");
    fails(&o, &["in.gltf", "budget", "alias"]);
    eprintln!("inspect, 1500 accessors aliasing one 1 MB view: {t:?}");
}

/// An OBJ with one polygon: `n - 1` corners on the segment y = 0, x in [0, 1], and an apex
/// above its middle (simple: its triangulation is the apex's fan of n - 2 triangles).
fn run_and_apex_obj(n: usize) -> String {
    let mut text = String::new();
    for i in 0..n - 1 {
        text += &format!("v {} 0 0\n", i as f64 / (n - 2) as f64);
    }
    text += "v 0.5 1 0\nf";
    for i in 1..=n {
        text += &format!(" {i}");
    }
    text + "\n"
}

#[test]
fn large_obj_polygons_along_a_line_import_and_bake_in_bounded_time() {
    // Corners along a line through the triangulator's centre: 11 s of work each for the
    // import and the bake of 100k corners when they were bulk-loaded by a sweep around that
    // centre (0.6 s and 1.1 s now; 300k corners: bench/results/hardening.md).
    let dir = temp_dir("h11-polygon");
    let input = dir.join("run100k.obj");
    std::fs::write(&input, run_and_apex_obj(100_000)).unwrap();
    let (o, t) = timed_ok_or_clear(&["inspect", s(&input)], "inspect of a 100k-corner polygon");
    assert!(o.status.success(), "{}", stderr(&o));
    // The fan of the apex: n - 2 triangles, 3 (n - 2) indices.
    let listing = String::from_utf8_lossy(&o.stdout);
    assert!(
        listing.contains(&(3 * (100_000 - 2)).to_string()),
        "{listing}"
    );
    eprintln!("inspect of a 100k-corner polygon along a line: {t:?}");
    let out = dir.join("o.glb");
    let (o, t) = timed_ok_or_clear(
        &["bake", s(&input), "-o", s(&out), "-q"],
        "bake of a 100k-corner polygon",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j = read_json_any(&out);
    let import = &j["asset"]["extras"]["curvbake_obj_import"];
    assert_eq!(import["polygons_triangulated_cdt"], json!(1), "{import}");
    assert_eq!(import["polygons_fan_fallback"], json!(0), "{import}");
    eprintln!("bake of a 100k-corner polygon along a line: {t:?}");
}

#[test]
fn morph_targets_sharing_one_accessor_are_counted() {
    let dir = temp_dir("h8-morph");
    let (p, t) = uv_sphere(1.0, 12, 24, false);
    let mut b = Builder::new();
    let mut prim = b.tri_primitive(&p, &t);
    let d = b.vec3(&p);
    prim["targets"] = Value::Array(vec![json!({"POSITION": d}); 3000]);
    b.mesh("morph", vec![prim]);
    let glb = b.glb();
    let input = dir.join("in.glb");
    std::fs::write(&input, &glb).unwrap();
    let out = dir.join("o.glb");
    let (o, t) = timed_ok_or_clear(
        &["bake", s(&input), "-o", s(&out), "-q", "--morph-targets"],
        "3000 morph targets",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    eprintln!(
        "3000 targets sharing one accessor ({} bytes): {t:?}",
        glb.len()
    );
    // Identical targets share one delta accessor: the output stays small.
    let out_len = std::fs::metadata(&out).unwrap().len() as usize;
    assert!(
        out_len < 2 * glb.len() + 100_000,
        "{out_len} vs {}",
        glb.len()
    );
    let j = read_json_any(&out);
    let targets = j["meshes"][0]["primitives"][0]["targets"]
        .as_array()
        .unwrap();
    assert!(targets
        .iter()
        .all(|x| x["_CURVATURE"] == targets[0]["_CURVATURE"]));
    // 3000 distinct target accessors aliasing one view: each must be estimated, so they are
    // counted against the budget and refused clearly.
    let mut b = Builder::new();
    let (p, t) = uv_sphere(1.0, 40, 80, false);
    let mut prim = b.tri_primitive(&p, &t);
    let d = b.vec3(&p);
    let dj = b.json["accessors"][d].clone();
    let targets: Vec<Value> = (0..3000)
        .map(|_| json!({"POSITION": b.accessor(dj.clone())}))
        .collect();
    prim["targets"] = Value::Array(targets);
    b.mesh("morph", vec![prim]);
    std::fs::write(&input, b.glb()).unwrap();
    let (o, t) = timed_ok_or_clear(
        &["bake", s(&input), "-o", s(&out), "--morph-targets"],
        "3000 distinct aliased targets",
    );
    fails(&o, &["in.glb", "target", "budget"]);
    eprintln!("3000 distinct targets aliasing one view: {t:?}");
}

// ---- 10, 11. messages ----------------------------------------------------------------------------

#[test]
fn inspect_shortens_huge_names_instead_of_panicking() {
    let dir = temp_dir("h8-names");
    let mut b = sphere();
    let long = "n".repeat(70_000);
    b.json["meshes"][0]["name"] = json!(long);
    b.json["meshes"][0]["primitives"][0]["attributes"][format!("_{long}")] = json!(0);
    let input = dir.join("in.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let o = run(&["inspect", s(&input)]);
    assert!(o.status.success(), "{:?} {}", o.status, stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("…"), "{text}");
    assert!(text.contains("shortened"));
    assert!(text.lines().all(|l| l.chars().count() < 2000));
    // An OBJ object name of 70 000 characters too.
    let obj = format!("o {long}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::fs::write(dir.join("long.obj"), obj).unwrap();
    let o = run(&["inspect", s(&dir.join("long.obj"))]);
    assert!(o.status.success(), "{:?} {}", o.status, stderr(&o));
}

#[test]
fn control_characters_never_break_the_one_line_error() {
    let dir = temp_dir("h8-newline");
    let b = sphere();
    std::fs::write(
        dir.join("m.gltf"),
        b.gltf_external("evil\nname\r\u{1b}[2J.bin"),
    )
    .unwrap();
    for o in [
        run(&["bake", s(&dir.join("m.gltf")), "-o", s(&dir.join("o.glb"))]),
        run(&["inspect", s(&dir.join("m.gltf"))]),
    ] {
        let e = fails(&o, &["m.gltf", "buffer 0", "evil\\nname\\r\\u{1b}[2J.bin"]);
        assert!(!e.contains('\u{1b}'), "{e:?}");
    }
    // A file name with a newline.
    let weird = dir.join("two\nlines.glb");
    std::fs::write(&weird, b"not a glb").unwrap();
    fails(
        &run(&["bake", s(&weird), "-o", s(&dir.join("o.glb"))]),
        &["two\\nlines.glb"],
    );
    // Names in inspect tables are escaped too.
    let mut b = sphere();
    b.json["meshes"][0]["name"] = json!("a\nb");
    std::fs::write(dir.join("n.glb"), b.glb()).unwrap();
    let o = run(&["inspect", s(&dir.join("n.glb"))]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("a\\nb"));
}

// ---- 12. numerics at the ends of f32 ----------------------------------------------------------

fn sphere_at(r: f64) -> Vec<u8> {
    let (p, t) = uv_sphere(r, 12, 24, false);
    let mut b = Builder::new();
    let prim = b.tri_primitive(&p, &t);
    b.mesh("tiny", vec![prim]);
    b.glb()
}

#[test]
fn valid_spheres_at_extreme_scales_never_get_an_internal_error() {
    let dir = temp_dir("h8-scale");
    let out = dir.join("o.glb");
    for r in [1e-44, 1e-40, 1e-30, 1e30, 1e37] {
        let input = dir.join(format!("s{r:e}.glb"));
        std::fs::write(&input, sphere_at(r)).unwrap();
        let o = run(&["bake", s(&input), "-o", s(&out), "-q"]);
        let e = stderr(&o);
        assert!(!e.contains("internal"), "r = {r:e}: {e}");
        if o.status.success() {
            let j = read_json_any(&out);
            let v = read_f32_accessor(&j, &glb_bin(&out).unwrap(), 2);
            assert!(v.iter().all(|x| x.is_finite()), "r = {r:e}");
        } else {
            fails(&o, &["mesh 0", "--normalize bbox"]);
            assert!(!out.exists());
        }
        if r == 1e-40 {
            assert!(!o.status.success(), "H ~ 1e40 cannot be stored in f32");
        }
        // Scale-free values always fit.
        let o = run(&[
            "bake",
            s(&input),
            "-o",
            s(&out),
            "-q",
            "--normalize",
            "bbox",
        ]);
        if r >= 1e-40 {
            assert!(o.status.success(), "r = {r:e}: {}", stderr(&o));
            let j = read_json_any(&out);
            let v = read_f32_accessor(&j, &glb_bin(&out).unwrap(), 2);
            assert!(
                v.iter().all(|x| x.is_finite() && *x > 1.0 && *x < 10.0),
                "r = {r:e}"
            );
        }
        assert!(!stderr(&o).contains("internal"), "{}", stderr(&o));
        let _ = std::fs::remove_file(&out);
    }
}

// ---- 13. memory ---------------------------------------------------------------------------------

#[test]
fn a_bake_that_needs_more_memory_than_allowed_fails_early_and_clearly() {
    let dir = temp_dir("h8-memory");
    let input = dir.join("in.glb");
    let (p, t) = uv_sphere(1.0, 100, 200, false);
    let mut b = Builder::new();
    let prim = b.tri_primitive(&p, &t);
    b.mesh("m", vec![prim]);
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join("o.glb");
    let o = run(&["bake", s(&input), "-o", s(&out), "--max-memory", "1M"]);
    fails(&o, &["in.glb", "memory", "--max-memory"]);
    assert!(!out.exists());
    let o = Command::new(bin())
        .args(["bake", s(&input), "-o", s(&out)])
        .env("CURVBAKE_MAX_MEMORY", "2M")
        .output()
        .unwrap();
    fails(&o, &["in.glb", "memory", "CURVBAKE_MAX_MEMORY"]);
    let o = run(&["bake", s(&input), "-o", s(&out), "-q", "--max-memory", "1G"]);
    assert!(o.status.success(), "{}", stderr(&o));
    fails(
        &run(&["bake", s(&input), "-o", s(&out), "--max-memory", "lots"]),
        &["--max-memory"],
    );
}

// ---- calibration records -------------------------------------------------------------------------

/// A sphere whose one material carries `lighting` as its `extras.curvature_lighting`.
fn sphere_with_lighting(lighting: Option<Value>) -> Builder {
    let mut b = sphere();
    let m = b.material("mat", lighting.map(|l| json!({ "curvature_lighting": l })));
    b.json["meshes"][0]["primitives"][0]["material"] = json!(m);
    b
}

#[test]
fn a_calibration_radius_outside_its_range_is_refused_wherever_it_is_read() {
    let dir = temp_dir("h3-radius");
    let input = dir.join("in.glb");
    std::fs::write(&input, sphere_with_lighting(None).glb()).unwrap();
    let out = dir.join("o.glb");
    let lighting = |r: Value| {
        json!({"diffuse_gain": {"alpha": 0.5, "mu": 0.0, "sigma": 1.0},
               "calibration": {"curvature_radius": r}})
    };
    for bad in [
        json!(-1.0),
        json!("x"),
        json!(1e300),
        json!(0.0),
        json!(null),
    ] {
        // In a profile, keyed by material and bare.
        let prof = dir.join("p.json");
        for profile in [
            json!({"materials": {"mat": lighting(bad.clone())}}),
            lighting(bad.clone()),
        ] {
            std::fs::write(&prof, profile.to_string()).unwrap();
            let o = run(&["bake", s(&input), "-o", s(&out), "--profile", s(&prof)]);
            fails(&o, &["p.json", "calibration.curvature_radius", "(0, 1]"]);
            assert!(!out.exists(), "{bad}");
        }
        // In the input's material: bake and preview refuse it too.
        let marked = dir.join("marked.glb");
        std::fs::write(
            &marked,
            sphere_with_lighting(Some(lighting(bad.clone()))).glb(),
        )
        .unwrap();
        let o = run(&["bake", s(&marked), "-o", s(&out)]);
        fails(
            &o,
            &["marked.glb", "material 0", "calibration.curvature_radius"],
        );
        assert!(!out.exists(), "{bad}");
        let png = dir.join("p.png");
        let o = run(&["preview", s(&marked), "-o", s(&png)]);
        fails(&o, &["marked.glb", "calibration.curvature_radius"]);
        assert!(!png.exists(), "{bad}");
    }
    // A radius in range is taken: the bake uses the curvature it was calibrated on.
    let prof = dir.join("good.json");
    std::fs::write(
        &prof,
        json!({"materials": {"mat": lighting(json!(0.02))}}).to_string(),
    )
    .unwrap();
    let o = run(&[
        "bake",
        s(&input),
        "-o",
        s(&out),
        "--profile",
        s(&prof),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn preview_of_a_surface_the_standard_model_already_matches_prints_a_sane_figure() {
    // A flat square: nothing occludes or scatters, so the standard image is the reference
    // (the ratio of the errors once printed with 300 digits).
    let dir = temp_dir("h3-preview-ratio");
    let p = [
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let mut b = Builder::new();
    let mut prim = b.tri_primitive(&p, &[[0, 1, 2], [0, 2, 3]]);
    prim["material"] = json!(b.material("flat", None));
    b.mesh("square", vec![prim]);
    let input = dir.join("square.glb");
    std::fs::write(&input, b.glb()).unwrap();
    // A diffuse gain the square does not need: the modulated image errs, the standard not.
    let prof = dir.join("gain.json");
    std::fs::write(
        &prof,
        r#"{"diffuse_gain": {"alpha": 0.5, "mu": 0.0, "sigma": 1.0}}"#,
    )
    .unwrap();
    let png = dir.join("square.png");
    let o = run(&[
        "preview",
        s(&input),
        "-o",
        s(&png),
        "--size",
        "64",
        "--profile",
        s(&prof),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    // No figure in the summary runs to more than a dozen digits.
    let longest = e
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest <= 12, "a {longest}-character number in: {e}");
    assert!(e.contains("within one 8-bit step"), "{e}");
}

// ---- node scales ------------------------------------------------------------------------------------

/// The unit sphere drawn through a chain of nodes with these uniform scales (root first).
fn sphere_under(scales: &[f64]) -> Vec<u8> {
    let mut b = sphere();
    let n = scales.len();
    let nodes: Vec<Value> = scales
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let mut node = json!({ "scale": [s, s, s] });
            if k + 1 < n {
                node["children"] = json!([k + 1]);
            } else {
                node["mesh"] = json!(0);
            }
            node
        })
        .collect();
    b.json["nodes"] = json!(nodes);
    b.json["scenes"][0]["nodes"] = json!([0]);
    b.glb()
}

#[test]
fn extreme_node_scales_bake_scale_free_values_or_are_refused_never_zeros() {
    let dir = temp_dir("h3-node-scale");
    let out = dir.join("o.glb");
    let bake_values = |input: &Path, extra: &[&str]| -> Result<(Vec<f32>, Value), String> {
        let mut args = vec!["bake", s(input), "-o", s(&out), "-q"];
        args.extend_from_slice(extra);
        let o = run(&args);
        if !o.status.success() {
            let e = fails(&o, &[]);
            assert!(!out.exists());
            return Err(e);
        }
        let j = read_json_any(&out);
        let acc = j["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
            .as_u64()
            .unwrap() as usize;
        let v = read_f32_accessor(&j, &glb_bin(&out).unwrap(), acc);
        let rec = j["meshes"][0]["primitives"][0]["extras"]["curvbake"].clone();
        let _ = std::fs::remove_file(&out);
        Ok((v, rec))
    };
    let plain = dir.join("plain.glb");
    std::fs::write(&plain, sphere_under(&[1.0])).unwrap();
    let (reference, _) = bake_values(&plain, &["--normalize", "bbox"]).unwrap();
    assert!(
        reference.iter().all(|&x| x > 1.0),
        "the unit sphere's H x diagonal"
    );
    for scales in [
        vec![1e-100],
        vec![1e-80],
        vec![1e80],
        vec![1e100],
        vec![1e-30, 1e-30, 1e-30],
        vec![1e30, 1e30, 1e30],
    ] {
        let input = dir.join("scaled.glb");
        std::fs::write(&input, sphere_under(&scales)).unwrap();
        let s: f64 = scales.iter().product();
        // Values per world unit would be ~1/s: refused, with what to do.
        let e = bake_values(&input, &[]).unwrap_err();
        assert!(
            e.contains("scaled.glb") && e.contains("world units across"),
            "{s:e}: {e}"
        );
        assert!(e.contains("--normalize bbox"), "{e}");
        // Scale-free values are the unscaled sphere's, and the record's length is in world units.
        let (v, rec) =
            bake_values(&input, &["--normalize", "bbox"]).unwrap_or_else(|e| panic!("{s:e}: {e}"));
        assert_eq!(v, reference, "{s:e}");
        let factor = rec["normalization"]["factor"].as_f64().unwrap();
        let diag = 2.0 * 3f64.sqrt();
        assert!(
            (factor / (diag * s) - 1.0).abs() < 0.05,
            "{s:e}: factor {factor:e}"
        );
    }
    // Moderate scales still bake in world units: H of the unit sphere drawn at s is 1/s.
    for s in [1e-20, 1e20] {
        let input = dir.join("moderate.glb");
        std::fs::write(&input, sphere_under(&[s])).unwrap();
        let (v, _) = bake_values(&input, &[]).unwrap();
        let mean = v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
        assert!((mean * s - 1.0).abs() < 0.05, "{s:e}: mean H {mean:e}");
    }
}

// ---- superseded .bin files ---------------------------------------------------------------------------

fn bins(dir: &Path) -> Vec<String> {
    names(dir)
        .into_iter()
        .filter(|n| n.ends_with(".bin"))
        .collect()
}

#[test]
fn rebaking_a_gltf_leaves_one_pair_and_keeps_a_bin_something_else_references() {
    let dir = temp_dir("h3-bins");
    let input = dir.join("in.glb");
    std::fs::write(&input, seam_split_sphere(true).glb()).unwrap();
    let out_dir = dir.join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let out = out_dir.join("o.gltf");
    // A user's file that only looks like one of ours, referenced by nothing: never touched.
    std::fs::write(out_dir.join("o.0badf00d.bin"), b"mine").unwrap();
    let mine = 1;
    for smooth in ["0", "1", "2", "3", "3", "4"] {
        let o = run(&["bake", s(&input), "-o", s(&out), "-q", "--smooth", smooth]);
        assert!(o.status.success(), "{}", stderr(&o));
        let uri = check_pair(&out).unwrap();
        assert_eq!(
            bins(&out_dir).len(),
            1 + mine,
            "--smooth {smooth}: {:?}",
            names(&out_dir)
        );
        assert!(bins(&out_dir).contains(&uri));
    }
    // In place: the replaced .gltf was the input, its bin goes with it.
    let o = run(&[
        "bake",
        s(&out),
        "-o",
        s(&out),
        "-q",
        "--overwrite-input",
        "--smooth",
        "6",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let uri = check_pair(&out).unwrap();
    assert_eq!(bins(&out_dir).len(), 1 + mine, "{:?}", names(&out_dir));
    // A copy of the .gltf references the current bin: a re-bake keeps it for the copy.
    std::fs::copy(&out, out_dir.join("copy.gltf")).unwrap();
    let o = run(&["bake", s(&input), "-o", s(&out), "-q", "--smooth", "7"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(check_pair(&out_dir.join("copy.gltf")).unwrap(), uri);
    assert_ne!(check_pair(&out).unwrap(), uri);
    assert_eq!(bins(&out_dir).len(), 2 + mine, "{:?}", names(&out_dir));
    assert_eq!(
        std::fs::read(out_dir.join("o.0badf00d.bin")).unwrap(),
        b"mine"
    );
    // Concurrent bakes into one .gltf leave one pair once they are done.
    std::fs::remove_file(out_dir.join("copy.gltf")).unwrap();
    let procs: Vec<_> = (0..8)
        .map(|k| {
            Command::new(bin())
                .args([
                    "bake",
                    s(&input),
                    "-o",
                    s(&out),
                    "-q",
                    "--smooth",
                    &(k % 5).to_string(),
                ])
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for p in procs {
        let o = p.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = run(&["bake", s(&input), "-o", s(&out), "-q", "--smooth", "9"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let current = check_pair(&out).unwrap();
    let mut left: Vec<String> = bins(&out_dir)
        .into_iter()
        .filter(|b| *b != current)
        .collect();
    left.sort();
    // Besides the pair: the user's file, and the bin the copy kept (no bake replaced a .gltf
    // that referenced it since).
    let mut expected = vec!["o.0badf00d.bin".to_string(), uri];
    expected.sort();
    assert_eq!(left, expected);
}

// ---- COLOR_1 continuity ------------------------------------------------------------------------------

#[test]
fn color1_and_portable_never_write_color_1_without_color_0() {
    let dir = temp_dir("h3-color1");
    let input = dir.join("in.glb");
    std::fs::write(&input, sphere().glb()).unwrap();
    let out = dir.join("o.glb");
    let attrs = |j: &Value| j["meshes"][0]["primitives"][0]["attributes"].clone();
    let bake = |input: &Path, extra: &[&str]| -> Value {
        let mut args = vec!["bake", s(input), "-o", s(&out), "-q"];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        read_json_any(&out)
    };
    for pack in ["color1", "portable"] {
        let j = bake(&input, &["--pack", pack]);
        let a = attrs(&j);
        let c0 = a["COLOR_0"]
            .as_u64()
            .unwrap_or_else(|| panic!("{pack}: no COLOR_0 beside COLOR_1: {a}"))
            as usize;
        assert!(a["COLOR_1"].is_u64());
        // White: the base colour is left as it is.
        let white = read_f32_accessor(&j, &glb_bin(&out).unwrap(), c0);
        let vertices = j["accessors"][a["POSITION"].as_u64().unwrap() as usize]["count"]
            .as_u64()
            .unwrap();
        assert_eq!(white.len() as u64, 3 * vertices);
        assert!(white.iter().all(|&x| x == 1.0), "{pack}");
        assert_eq!(j["accessors"][c0]["type"], "VEC3");
        let rec = &j["meshes"][0]["primitives"][0]["extras"]["curvbake"];
        assert_eq!(rec["neutral_color_0"].as_u64(), Some(c0 as u64), "{pack}");
        // Re-baking the output in place keeps one white COLOR_0; a switch to another pack
        // removes it with COLOR_1, and so does a switch to color:r (which creates its own).
        let again = dir.join("again.glb");
        std::fs::copy(&out, &again).unwrap();
        let j2 = bake(&again, &["--pack", pack]);
        assert_eq!(
            j2["accessors"].as_array().unwrap().len(),
            j["accessors"].as_array().unwrap().len()
        );
        assert!(attrs(&j2)["COLOR_0"].is_u64());
        let j3 = bake(&again, &["--pack", "custom"]);
        let a3 = attrs(&j3);
        assert!(
            a3.get("COLOR_0").is_none() && a3.get("COLOR_1").is_none(),
            "{pack} -> custom: {a3}"
        );
        let j4 = bake(&again, &["--pack", "color:r"]);
        let rec4 = &j4["meshes"][0]["primitives"][0]["extras"]["curvbake"];
        assert_eq!(
            rec4["replaced"]["COLOR_0"],
            Value::Null,
            "curvbake's white is not the user's colour"
        );
        assert!(attrs(&j4).get("COLOR_1").is_none());
    }
    // A primitive with its own vertex colours keeps them, untouched, beside COLOR_1.
    let mut b = sphere();
    let n = b.json["accessors"][0]["count"].as_u64().unwrap() as usize;
    let colours: Vec<[f64; 3]> = (0..n).map(|i| [0.2, (i % 7) as f64 / 7.0, 0.9]).collect();
    let ca = b.vec3(&colours);
    b.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(ca);
    let coloured = dir.join("coloured.glb");
    std::fs::write(&coloured, b.glb()).unwrap();
    let j = bake(&coloured, &["--pack", "color1"]);
    assert_eq!(attrs(&j)["COLOR_0"].as_u64(), Some(ca as u64));
    assert!(j["meshes"][0]["primitives"][0]["extras"]["curvbake"]
        .get("neutral_color_0")
        .is_none());
}

// ---- in-place re-bakes ---------------------------------------------------------------------------------

/// `f.glb` baked in place with `args` (after `--overwrite-input`); the bytes written.
fn bake_in_place(file: &Path, args: &[&str]) -> Vec<u8> {
    let mut all = vec!["bake", s(file), "-o", s(file), "-q", "--overwrite-input"];
    all.extend_from_slice(args);
    let o = run(&all);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    std::fs::read(file).unwrap()
}

#[test]
fn rebakes_in_place_with_the_same_settings_give_the_bytes_of_one() {
    let dir = temp_dir("h3-rebake");
    let input = dir.join("in.glb");
    std::fs::write(&input, seam_split_sphere(true).glb()).unwrap();
    let file = dir.join("f.glb");
    for settings in [
        &[][..],
        &["--principal"][..],
        &["--pack", "portable"][..],
        &["--pack", "color:r"][..],
    ] {
        std::fs::copy(&input, &file).unwrap();
        let once = bake_in_place(&file, settings);
        for _ in 0..3 {
            assert_eq!(
                bake_in_place(&file, settings),
                once,
                "{settings:?}: a re-bake changed the bytes"
            );
        }
    }
}

#[test]
fn rebakes_in_place_with_alternating_settings_stay_bounded() {
    let dir = temp_dir("h3-rebake-alternating");
    let file = dir.join("f.glb");
    std::fs::write(&file, seam_split_sphere(true).glb()).unwrap();
    // Twenty re-bakes alternating pack, --principal and the estimator: the file stops growing
    // once every layout has been written once.
    let cycle: [&[&str]; 4] = [
        &["--principal"],
        &["--pack", "texcoord:1", "--smooth", "3"],
        &["--pack", "portable"],
        &["--preset", "fast"],
    ];
    let sizes: Vec<usize> = (0..20)
        .map(|k| bake_in_place(&file, cycle[k % 4]).len())
        .collect();
    assert_eq!(sizes[8..12], sizes[16..20], "sizes per re-bake: {sizes:?}");
}

// ---- stdout and stderr ---------------------------------------------------------------------------

/// The write end of a pipe whose reader is already gone: every write fails with `EPIPE`.
fn closed_pipe() -> Stdio {
    use std::os::fd::{FromRawFd, OwnedFd};
    let mut fds = [0; 2];
    // SAFETY: `pipe` fills both descriptors on success; each is closed or owned exactly once.
    unsafe {
        assert_eq!(libc::pipe(fds.as_mut_ptr()), 0);
        libc::close(fds[0]);
        Stdio::from(OwnedFd::from_raw_fd(fds[1]))
    }
}

fn dev_full() -> Stdio {
    Stdio::from(
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap(),
    )
}

/// Runs the binary with the given stdout and stderr; stdin is empty.
fn run_with(args: &[&str], out: Stdio, err: Stdio) -> Output {
    Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .output()
        .unwrap()
}

#[test]
fn a_closed_or_full_stdout_or_stderr_ends_with_exit_1_never_a_panic() {
    let dir = temp_dir("h24-stdio");
    let input = dir.join("in.glb");
    std::fs::write(&input, sphere().glb()).unwrap();
    let out = dir.join("out.glb");
    let out_dir = dir.join("batch");
    let inspect = ["inspect", s(&input)];
    let shader = ["shader", "--lang", "wgsl"];
    let batch = ["bake", s(&input), "--out-dir", s(&out_dir), "-q"];
    // A reader that went away: quiet exit 1.
    for args in [&inspect[..], &shader[..], &batch[..]] {
        let o = run_with(args, closed_pipe(), Stdio::piped());
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert_eq!(
            stderr(&o),
            "",
            "{args:?}: a closed pipe is not an error to print"
        );
    }
    // A full stdout: exit 1 with the one-line reason.
    for args in [&inspect[..], &shader[..], &batch[..]] {
        let o = run_with(args, dev_full(), Stdio::piped());
        let e = fails(&o, &["stdout"]);
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
    // A full stderr, on success (the bake's summary) and on failure (the error line).
    let bake = ["bake", s(&input), "-o", s(&out)];
    let missing = ["bake", "/nonexistent/in.glb", "-o", s(&out)];
    for args in [&bake[..], &missing[..], &inspect[..]] {
        let o = run_with(args, Stdio::null(), dev_full());
        let code = o.status.code();
        if args == &inspect[..] {
            assert_eq!(code, Some(0), "inspect writes nothing to stderr");
        } else {
            assert_eq!(code, Some(1), "{args:?}: a full stderr ends with exit 1");
        }
    }
    // Both closed or full at once.
    let o = run_with(&missing, closed_pipe(), dev_full());
    assert_eq!(o.status.code(), Some(1));
}

// ---- every output path, checked before the work ------------------------------------------------

#[test]
fn summary_calibrate_and_preview_outputs_never_replace_an_input_and_are_checked_first() {
    let dir = temp_dir("h24-guard");
    let b = sphere_with_lighting(None);
    let input = dir.join("in.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let gltf = dir.join("a.gltf");
    std::fs::write(&gltf, b.gltf_external("a.bin")).unwrap();
    std::fs::write(dir.join("a.bin"), &b.bin).unwrap();
    let out_dir = dir.join("out");
    let intact = |what: &str| {
        assert_eq!(
            std::fs::read(&input).unwrap(),
            b.glb(),
            "{what}: input intact"
        );
        assert_eq!(std::fs::read(dir.join("a.bin")).unwrap(), b.bin, "{what}");
        assert_eq!(
            std::fs::read(&gltf).unwrap(),
            b.gltf_external("a.bin"),
            "{what}"
        );
        assert!(!out_dir.exists(), "{what}: nothing baked, no output folder");
    };
    let spelled = format!("{}/./in.glb", s(&dir));
    let missing = dir.join("no/such/summary.json");
    for (summary, what) in [
        (s(&input), "the input"),
        (spelled.as_str(), "the input spelled differently"),
        (s(&dir.join("a.bin")), "a file an input references"),
        (s(&out_dir.join("in.glb")), "an output of the batch"),
        (s(&missing), "a missing folder"),
    ] {
        let args = ["bake", s(&input), s(&gltf), "--out-dir", s(&out_dir)];
        let o = run(&[&args[..], &["-q", "--summary", summary]].concat());
        fails(&o, &["--summary"]);
        intact(what);
    }
    // calibrate's profile and preview's PNG: onto the input or into a missing folder.
    for cmd in ["calibrate", "preview"] {
        for (target, needle) in [
            (s(&gltf), "the input"),
            (s(&dir.join("a.bin")), "references"),
            (s(&missing), "does not exist"),
        ] {
            let o = run(&[cmd, s(&gltf), "-o", target, "-q"]);
            fails(&o, &["-o", needle]);
            intact(cmd);
        }
    }
}

#[test]
fn a_batch_output_never_overwrites_a_file_another_input_references() {
    let dir = temp_dir("h24-batch-refs");
    let b = sphere();
    let (src, other) = (dir.join("src"), dir.join("other"));
    std::fs::create_dir_all(&src).unwrap();
    std::fs::create_dir_all(&other).unwrap();
    // a.gltf's buffer is named b.glb, the output name of other/b.glb baked into src/.
    std::fs::write(src.join("a.gltf"), b.gltf_external("b.glb")).unwrap();
    std::fs::write(src.join("b.glb"), &b.bin).unwrap();
    std::fs::write(other.join("b.glb"), b.glb()).unwrap();
    let summary = dir.join("summary.json");
    let o = run(&[
        "bake",
        s(&src.join("a.gltf")),
        s(&other.join("b.glb")),
        "--out-dir",
        s(&src),
        "--overwrite-input",
        "-q",
        "--summary",
        s(&summary),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(src.join("b.glb")).unwrap(),
        b.bin,
        "referenced buffer intact"
    );
    let j: Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(j["files"][0]["status"], json!("ok"), "{j}");
    assert_eq!(j["files"][1]["status"], json!("failed"), "{j}");
    let e = j["files"][1]["error"].as_str().unwrap();
    assert!(e.contains("b.glb") && e.contains("a.gltf"), "{e}");
    assert_eq!(e.lines().count(), 1);
}

#[test]
fn calibrate_preview_and_auto_effects_refuse_up_front_what_exceeds_the_memory_limit() {
    let dir = temp_dir("h24-memory");
    let input = dir.join("in.glb");
    let (p, t) = uv_sphere(1.0, 60, 120, false);
    let mut b = Builder::new();
    let prim = b.tri_primitive(&p, &t);
    b.mesh("m", vec![prim]);
    let m = b.material("mat", None);
    b.json["meshes"][0]["primitives"][0]["material"] = json!(m);
    std::fs::write(&input, b.glb()).unwrap();
    // A limit the plain bake fits in but the ray tracing does not.
    let plain = run(&[
        "bake",
        s(&input),
        "-o",
        s(&dir.join("p.glb")),
        "-q",
        "--max-memory",
        "4M",
    ]);
    assert!(plain.status.success(), "{}", stderr(&plain));
    let (json_out, png, glb) = (dir.join("o.json"), dir.join("o.png"), dir.join("o.glb"));
    let cases: [(&[&str], &Path); 3] = [
        (&["calibrate", s(&input), "-o", s(&json_out)], &json_out),
        (&["preview", s(&input), "-o", s(&png)], &png),
        (
            &["bake", s(&input), "-o", s(&glb), "--effects", "auto"],
            &glb,
        ),
    ];
    for (args, out) in cases {
        let o = run(&[args, &["--max-memory", "4M"]].concat());
        let e = fails(&o, &["in.glb", "memory", "MiB", "--max-memory"]);
        assert!(e.contains("allowed"), "{e}");
        assert!(!out.exists(), "{args:?}: no output");
        let o = Command::new(bin())
            .args(args)
            .env("CURVBAKE_MAX_MEMORY", "4M")
            .output()
            .unwrap();
        fails(&o, &["in.glb", "memory", "CURVBAKE_MAX_MEMORY"]);
        assert!(!out.exists());
    }
}

/// The bytes a refusal's "needs about 1.23 MiB" states.
fn stated_need(e: &str) -> f64 {
    let rest = e.split("needs about ").nth(1).expect("a need");
    let mut it = rest.split_whitespace();
    let n: f64 = it.next().unwrap().parse().unwrap();
    let unit = match it.next().unwrap() {
        "bytes" => 1.0,
        "KiB" => 1024.0,
        "MiB" => 1024.0 * 1024.0,
        u => panic!("unit {u}"),
    };
    n * unit
}

#[test]
fn a_batch_shares_one_memory_limit_and_refuses_only_the_file_that_exceeds_it() {
    let dir = temp_dir("h24-batch-memory");
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    let sphere_glb = |rings: usize| {
        let (p, t) = uv_sphere(1.0, rings, 2 * rings, false);
        let mut b = Builder::new();
        let prim = b.tri_primitive(&p, &t);
        b.mesh("m", vec![prim]);
        b.glb()
    };
    for name in ["a", "b", "c", "d"] {
        std::fs::write(src.join(format!("{name}.glb")), sphere_glb(60)).unwrap();
    }
    std::fs::write(src.join("big.glb"), sphere_glb(150)).unwrap();
    // One small file's need, from its refusal under a tiny limit (past the load's own check).
    let mut tiny = 1024u64;
    let need = loop {
        let o = run(&[
            "bake",
            s(&src.join("a.glb")),
            "-o",
            s(&dir.join("x.glb")),
            "--max-memory",
            &tiny.to_string(),
        ]);
        let e = fails(&o, &["memory"]);
        if e.contains("the bake needs") {
            break stated_need(&e);
        }
        tiny = (stated_need(&e) * 1.02) as u64;
    };
    // Each small file fits alone, no two fit together, the big one never fits.
    let limit = format!("{}", (need * 1.5) as u64);
    let summary = dir.join("summary.json");
    let out = dir.join("out");
    let o = run(&[
        "bake",
        s(&src),
        "--out-dir",
        s(&out),
        "-q",
        "--max-memory",
        &limit,
        "--summary",
        s(&summary),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let j: Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    for f in j["files"].as_array().unwrap() {
        let input = f["input"].as_str().unwrap();
        if input.ends_with("big.glb") {
            assert_eq!(f["status"], json!("failed"), "{f}");
            let e = f["error"].as_str().unwrap();
            assert!(e.contains("big.glb") && e.contains("--max-memory"), "{e}");
            assert!(stated_need(e) > need * 1.5, "{e}");
        } else {
            assert_eq!(f["status"], json!("ok"), "{f}");
        }
    }
    assert_eq!(j["ok"], json!(4));
    assert!(!out.join("big.glb").exists());
}

#[test]
fn a_batch_names_what_it_skips_and_counts_one_file_under_two_spellings_once() {
    let dir = temp_dir("h24-expand");
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("d.obj")).unwrap();
    std::fs::write(src.join("a.glb"), sphere().glb()).unwrap();
    mkfifo(&src.join("f.glb"));
    std::os::unix::fs::symlink(src.join("gone.glb"), src.join("x.gltf")).unwrap();
    let spelled = format!("{}/./a.glb", s(&src));
    let out = dir.join("out");
    let summary = dir.join("summary.json");
    let o = run(&[
        "bake",
        s(&src.join("a.glb")),
        &spelled,
        s(&src),
        "--out-dir",
        s(&out),
        "--summary",
        s(&summary),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(j["inputs"], json!(1), "{j}");
    let skipped: Vec<(String, String)> = j["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| {
            let p = k["path"].as_str().unwrap();
            let name = Path::new(p)
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned();
            (name, k["reason"].as_str().unwrap().to_string())
        })
        .collect();
    assert_eq!(
        skipped,
        vec![
            ("d.obj".to_string(), "a folder".to_string()),
            ("f.glb".to_string(), "a FIFO, device or socket".to_string()),
            ("x.gltf".to_string(), "a dangling link".to_string()),
        ]
    );
    let e = stderr(&o);
    for name in ["d.obj", "f.glb", "x.gltf"] {
        assert!(
            e.lines()
                .any(|l| l.contains("note: skipped") && l.contains(name)),
            "{e}"
        );
    }
    assert_eq!(names(&out), vec!["a.glb"]);
}
