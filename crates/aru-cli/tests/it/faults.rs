//! Faults injected into the commands that write files: SIGKILL at many moments, a full disk,
//! a read-only target, two writers on one `--out`. After each, `--out` holds the previous set
//! or the new one, whole, and nothing else; the next run removes what a killed one left.

use crate::common::{aru_in, fails, ok, tmp};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Every file of a directory with its bytes, by its path relative to `dir` (recursive:
/// `reproduce` writes `sweeps/PART/...`).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_str().unwrap().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The hidden files of runs beside `out`: staging directories, a set moved aside, the lock.
fn leftovers(out: &Path) -> Vec<String> {
    let name = out.file_name().unwrap().to_str().unwrap().to_string();
    std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with(&format!(".{name}.aru-")))
        .collect()
}

/// A complete set: the marker lists exactly the directory's other files.
fn is_complete(set: &BTreeMap<String, Vec<u8>>) -> bool {
    let Some(marker) = set.get(".aru-output") else {
        return false;
    };
    let m: serde_json::Value = serde_json::from_slice(marker).unwrap();
    let listed: Vec<String> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    // The marker lists every file, by its path in the set.
    let present: Vec<String> = set
        .keys()
        .filter(|k| *k != ".aru-output")
        .cloned()
        .collect();
    listed == present
}

fn args_with_out<'a>(args: &[&'a str], out: &'a str) -> Vec<&'a str> {
    let mut v = args.to_vec();
    v.extend(["--out", out]);
    v
}

/// Kills `args` (writing `out`, relative to `dir`) at `points` moments spread over its
/// running time, after a first complete run with `first`; after each kill `out` must be the
/// first set or a new complete set, whole; a final run must succeed and leave no leftovers.
fn kill_at_many_points(first: &[&str], args: &[&str], points: usize) {
    let dir = tmp();
    let out = dir.path().join("out");
    ok(dir.path(), &args_with_out(first, "out"));
    let old = snapshot(&out);
    assert!(is_complete(&old), "the first run's set is complete");

    // How long a run takes, so that the kills spread over it.
    let t0 = Instant::now();
    ok(dir.path(), &args_with_out(args, "out"));
    let full = t0.elapsed();
    let new = snapshot(&out);
    assert!(is_complete(&new));
    // Back to the first set for the kills.
    ok(dir.path(), &args_with_out(first, "out"));

    let mut seen_old = 0;
    let mut seen_new = 0;
    for i in 0..points {
        let at = full.mul_f64((i as f64 + 0.5) / points as f64);
        let mut child = Command::new(env!("CARGO_BIN_EXE_aru"))
            .args(args_with_out(args, "out"))
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(at);
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let now = snapshot(&out);
        assert!(
            is_complete(&now),
            "kill {i} at {at:?}: an incomplete set: {:?}",
            now.keys()
        );
        if same_set(&now, &old) {
            seen_old += 1;
        } else {
            assert!(
                same_set(&now, &new),
                "kill {i} at {at:?}: neither the old nor the new set: {:?}",
                now.keys()
            );
            seen_new += 1;
            // Back to the old set so the next kill has something to keep.
            ok(dir.path(), &args_with_out(first, "out"));
        }
    }
    assert!(
        seen_old > 0,
        "no kill landed before the swap ({seen_new} after)"
    );
    ok(dir.path(), &args_with_out(args, "out"));
    assert!(leftovers(&out).is_empty(), "{:?}", leftovers(&out));
}

/// Two sets are the same run's output: the same files with the same bytes, apart from the
/// wall-clock fields of JSON files and the report's times.
fn same_set(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>) -> bool {
    if a.keys().ne(b.keys()) {
        return false;
    }
    a.iter().all(|(k, x)| {
        let y = &b[k];
        if k.ends_with(".json") {
            let mut jx: serde_json::Value = serde_json::from_slice(x).unwrap();
            let mut jy: serde_json::Value = serde_json::from_slice(y).unwrap();
            strip_times(&mut jx);
            strip_times(&mut jy);
            // reproduce's "in less time" claim is judged on wall-clock time.
            for j in [&mut jx, &mut jy] {
                if let Some(serde_json::Value::Array(c)) = j.get_mut("claims") {
                    c.retain(|c| c["id"] != "mdp-small");
                }
            }
            jx == jy
        } else if k.ends_with(".html") {
            true
        } else {
            x == y
        }
    })
}

fn strip_times(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !(k.contains("time_s") || k == "steps_per_second" || k == "timing"));
            m.values_mut().for_each(strip_times);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_times),
        _ => {}
    }
}

#[test]
fn train_killed_anywhere_leaves_the_old_or_the_new_set() {
    kill_at_many_points(
        &["train", "--episodes", "50", "--seed", "1"],
        &["train", "--episodes", "3000", "--seeds", "2", "--seed", "7"],
        12,
    );
}

#[test]
fn map_killed_anywhere_leaves_the_old_or_the_new_set() {
    kill_at_many_points(
        &["map", "--resolution-m", "40"],
        &["map", "--resolution-m", "1", "--metric", "sinr"],
        10,
    );
}

#[test]
fn mdp_learn_and_link_killed_anywhere_leave_the_old_or_the_new_set() {
    let mdp = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../aru-rl/examples-data/two-state.json"
    );
    kill_at_many_points(
        &["mdp", "learn", mdp, "--algo", "sarsa", "--episodes", "10"],
        &[
            "mdp",
            "learn",
            mdp,
            "--algo",
            "q-learning",
            "--episodes",
            "400000",
        ],
        8,
    );
    kill_at_many_points(
        &["link", "ber", "--symbols", "200", "--snr-db", "10"],
        &["link", "ber", "--symbols", "600", "--snr-db", "0,20"],
        8,
    );
}

#[test]
fn reproduce_killed_anywhere_leaves_the_old_or_the_new_set() {
    kill_at_many_points(
        &[
            "reproduce",
            "--quick",
            "--set",
            "reproduce.quick_episodes=100",
        ],
        &["reproduce", "--quick"],
        6,
    );
}

#[test]
fn two_writers_on_one_out_cannot_mix() {
    let dir = tmp();
    let first = Command::new(env!("CARGO_BIN_EXE_aru"))
        .args([
            "train",
            "--episodes",
            "60000",
            "--seeds",
            "2",
            "--out",
            "out",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the first holds the lock (its staging directory exists).
    let t0 = Instant::now();
    while !leftovers(&dir.path().join("out"))
        .iter()
        .any(|n| n.contains("aru-stage"))
    {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the first run never started"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let err = fails(
        dir.path(),
        &["train", "--episodes", "10", "--seed", "9", "--out", "out"],
    );
    assert!(
        err.contains("in use by") && err.contains(&format!("pid {}", first.id())),
        "{err}"
    );
    let done = first.wait_with_output().unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["episodes"], 60000, "the set is the first run's, whole");
    assert!(is_complete(&snapshot(&dir.path().join("out"))));
}

#[test]
fn foreign_directories_root_and_the_current_directory_are_refused() {
    let dir = tmp();
    std::fs::create_dir(dir.path().join("paper")).unwrap();
    std::fs::write(dir.path().join("paper/draft.tex"), "keep me").unwrap();
    let err = fails(dir.path(), &["train", "--episodes", "10", "--out", "paper"]);
    assert!(
        err.contains("not an aru output") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("paper/draft.tex")).unwrap(),
        "keep me"
    );
    for out in ["/", ".", ".."] {
        let err = fails(
            dir.path(),
            &["train", "--episodes", "10", "--force", "--out", out],
        );
        assert!(
            err.contains("filesystem root") || err.contains("contains the current directory"),
            "{out}: {err}"
        );
    }
    // An empty directory and an earlier output are fine; --force replaces a foreign one.
    std::fs::create_dir(dir.path().join("empty")).unwrap();
    ok(dir.path(), &["train", "--episodes", "10", "--out", "empty"]);
    ok(dir.path(), &["train", "--episodes", "10", "--out", "empty"]);
    ok(
        dir.path(),
        &["train", "--episodes", "10", "--force", "--out", "paper"],
    );
    assert!(!dir.path().join("paper/draft.tex").exists());
}

#[test]
fn a_rerun_removes_only_what_its_marker_lists_and_never_a_nested_set() {
    let dir = tmp();
    let p = dir.path();
    let train = |out: &str, force: bool| {
        let mut a = vec!["train", "--episodes", "10", "--out", out];
        if force {
            a.push("--force");
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |args: Vec<String>| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(p, &a)
    };
    let refuse = |args: Vec<String>| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        fails(p, &a)
    };
    run(train("r", false));
    let first = snapshot(&p.join("r"));
    assert!(is_complete(&first));
    // A user's notes placed in an earlier output: the rerun refuses, naming them.
    std::fs::write(p.join("r/notes.md"), "keep me").unwrap();
    std::fs::create_dir(p.join("r/drafts")).unwrap();
    std::fs::write(p.join("r/drafts/a.txt"), "mine").unwrap();
    let e = refuse(train("r", false));
    assert!(
        e.contains("is an earlier aru output but also holds 2 entries")
            && e.contains("\"drafts\"")
            && e.contains("\"notes.md\"")
            && e.contains("not listed in its .aru-output marker")
            && e.contains("hint:")
            && e.contains("--force"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(p.join("r/notes.md")).unwrap(),
        "keep me"
    );
    std::fs::remove_file(p.join("r/notes.md")).unwrap();
    std::fs::remove_dir_all(p.join("r/drafts")).unwrap();
    assert_eq!(
        snapshot(&p.join("r")),
        first,
        "the refused run changed nothing"
    );

    // An output set nested in another: refused even with --force, left whole.
    run(train("r/sub", false));
    let sub = snapshot(&p.join("r/sub"));
    for force in [false, true] {
        let e = refuse(train("r", force));
        assert!(
            e.contains("holds another aru output set")
                && e.contains("r/sub")
                && e.contains("even with --force"),
            "{e}"
        );
        assert_eq!(snapshot(&p.join("r/sub")), sub);
    }
    // Deeper, inside a directory of a foreign tree replaced with --force: still refused.
    std::fs::create_dir_all(p.join("tree/a/b")).unwrap();
    std::fs::write(p.join("tree/x.txt"), "x").unwrap();
    run(train("tree/a/b/set", false));
    let e = refuse(train("tree", true));
    assert!(e.contains("tree/a/b/set"), "{e}");
    assert!(p.join("tree/x.txt").exists() && p.join("tree/a/b/set/summary.json").exists());

    // Moved out, the rerun replaces the set, and --force still replaces foreign files.
    std::fs::rename(p.join("r/sub"), p.join("sub")).unwrap();
    run(train("r", false));
    assert!(is_complete(&snapshot(&p.join("r"))));
    std::fs::write(p.join("r/notes.md"), "x").unwrap();
    run(train("r", true));
    assert!(!p.join("r/notes.md").exists());
    assert!(is_complete(&snapshot(&p.join("r"))));
    assert!(
        leftovers(&p.join("r")).is_empty(),
        "{:?}",
        leftovers(&p.join("r"))
    );
}

#[test]
fn no_lock_file_is_left_after_a_run_or_a_refusal() {
    let dir = tmp();
    let p = dir.path();
    // Success, twice (a new set, then a replaced one).
    for _ in 0..2 {
        ok(p, &["train", "--episodes", "10", "--out", "q"]);
        assert!(
            leftovers(&p.join("q")).is_empty(),
            "{:?}",
            leftovers(&p.join("q"))
        );
    }
    // Refused after the lock was taken (a foreign directory).
    std::fs::create_dir(p.join("paper")).unwrap();
    std::fs::write(p.join("paper/draft.tex"), "x").unwrap();
    fails(p, &["train", "--episodes", "10", "--out", "paper"]);
    assert!(
        leftovers(&p.join("paper")).is_empty(),
        "{:?}",
        leftovers(&p.join("paper"))
    );
    // A run that fails at its end: a user's file appears in --out while it runs, so the new set
    // is not swapped in (the file and the previous set are kept), and nothing is left beside.
    let before = snapshot(&p.join("q"));
    let long = Command::new(env!("CARGO_BIN_EXE_aru"))
        .args(["train", "--episodes", "60000", "--seeds", "2", "--out", "q"])
        .current_dir(p)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !leftovers(&p.join("q"))
        .iter()
        .any(|n| n.contains("aru-stage"))
    {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::fs::write(p.join("q/notes.md"), "written during the run").unwrap();
    let done = long.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--out changed during the run") && err.contains("notes.md"),
        "{err}"
    );
    let mut now = snapshot(&p.join("q"));
    assert_eq!(now.remove("notes.md").unwrap(), b"written during the run");
    assert_eq!(now, before, "the previous set is kept");
    assert!(
        leftovers(&p.join("q")).is_empty(),
        "{:?}",
        leftovers(&p.join("q"))
    );
    std::fs::remove_file(p.join("q/notes.md")).unwrap();
    // Every run in one directory: nothing hidden beside the results.
    let hidden: Vec<String> = std::fs::read_dir(p)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
}

/// A small tmpfs mounted for a test (root only), unmounted on drop.
struct Mount(PathBuf);

impl Mount {
    fn tmpfs(at: &Path, size: &str) -> Option<Mount> {
        if !rustix::process::geteuid().is_root() {
            eprintln!("skipped: mounting a tmpfs needs root");
            return None;
        }
        std::fs::create_dir_all(at).unwrap();
        let st = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(at)
            .status()
            .expect("mount runs");
        assert!(
            st.success(),
            "root but cannot mount a tmpfs at {}",
            at.display()
        );
        Some(Mount(at.to_path_buf()))
    }

    fn read_only(&self) {
        let st = Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(&self.0)
            .status()
            .unwrap();
        assert!(st.success());
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_fails_cleanly_and_keeps_the_previous_set() {
    let dir = tmp();
    let Some(m) = Mount::tmpfs(&dir.path().join("small"), "8m") else {
        return;
    };
    let small = m.0.clone();
    ok(&small, &["train", "--episodes", "20", "--out", "out"]);
    let old = snapshot(&small.join("out"));
    // Fill the disk to a few kilobytes, then ask for a set that cannot fit.
    let mut filled = 0;
    let ballast = small.join("ballast");
    {
        use std::io::Write;
        let mut f = std::fs::File::create(&ballast).unwrap();
        let block = vec![0u8; 4096];
        while f.write_all(&block).and_then(|_| f.sync_all()).is_ok() {
            filled += 1;
        }
    }
    assert!(filled > 10, "the ballast filled the disk ({filled} blocks)");
    let err = fails(
        &small,
        &["train", "--episodes", "3000", "--seed", "5", "--out", "out"],
    );
    assert!(
        err.contains("No space left") || err.contains("cannot"),
        "the error names the failure: {err}"
    );
    assert_eq!(
        snapshot(&small.join("out")),
        old,
        "the previous set is intact"
    );
    assert!(
        leftovers(&small.join("out")).is_empty(),
        "{:?}",
        leftovers(&small.join("out"))
    );
    std::fs::remove_file(&ballast).unwrap();
    ok(
        &small,
        &["train", "--episodes", "3000", "--seed", "5", "--out", "out"],
    );
}

#[test]
fn a_read_only_target_is_refused_before_any_work() {
    let dir = tmp();
    let Some(m) = Mount::tmpfs(&dir.path().join("ro"), "1m") else {
        return;
    };
    ok(&m.0, &["train", "--episodes", "20", "--out", "out"]);
    let old = snapshot(&m.0.join("out"));
    m.read_only();
    let t0 = Instant::now();
    let out = aru_in(
        &m.0,
        &[
            "train",
            "--episodes",
            "2000000",
            "--set",
            "grid.cells_x=20",
            "--out",
            "out",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("Read-only") && err.contains("--out"), "{err}");
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "refused before the training ({:?})",
        t0.elapsed()
    );
    assert_eq!(snapshot(&m.0.join("out")), old);
    // --save-mlp into the read-only filesystem is refused before the simulation too.
    let w = tmp();
    let err = fails(
        w.path(),
        &[
            "link",
            "ber",
            "--symbols",
            "200",
            "--receiver",
            "lmmse,mlp",
            "--out",
            "b",
            "--save-mlp",
            m.0.join("mlp.bin").to_str().unwrap(),
        ],
    );
    assert!(
        err.contains("--save-mlp") && err.contains("Read-only"),
        "{err}"
    );
    assert!(!w.path().join("b").exists(), "nothing was written");
}

/// The peak resident memory of `aru args` in `dir`, bytes, as the process itself reports it
/// (`ARU_REPORT_PEAK_MEMORY`: its own VmHWM; a parent's `wait4` would inherit the test
/// harness's peak across fork and exec), and whether it succeeded.
fn peak_rss(dir: &Path, args: &[&str]) -> (u64, bool) {
    let out = Command::new(env!("CARGO_BIN_EXE_aru"))
        .args(args)
        .current_dir(dir)
        .env("ARU_REPORT_PEAK_MEMORY", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err
        .lines()
        .find_map(|l| l.strip_prefix("aru: peak resident memory "))
        .unwrap_or_else(|| panic!("no peak reported: {err}"));
    let kb: u64 = line.trim_end_matches(" kB").trim().parse().unwrap();
    (kb * 1024, out.status.success())
}

/// The estimate in a refusal: "would need about X MB" (or GB, kB).
fn estimate_bytes(err: &str) -> u64 {
    let rest = err.split("would need about ").nth(1).expect(err);
    let mut it = rest.split_whitespace();
    let x: f64 = it.next().unwrap().parse().unwrap();
    let unit = it.next().unwrap();
    let scale = match unit {
        "kB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        "TB" => 1e12,
        other => panic!("unit {other}"),
    };
    (x * scale) as u64
}

#[test]
fn memory_estimates_cover_the_measured_peak() {
    let dir = tmp();
    for (what, args) in [
        (
            "a 300 x 300 grid",
            vec![
                "train",
                "--episodes",
                "5",
                "--set",
                "grid.cells_x=300",
                "--set",
                "grid.cells_y=300",
            ],
        ),
        (
            "20,000 episodes x 4 seeds",
            vec!["train", "--episodes", "20000", "--seeds", "4"],
        ),
        ("a map at 1 m", vec!["map", "--resolution-m", "1"]),
    ] {
        let mut refused = args.clone();
        refused.extend(["--max-memory-mb", "1", "--out", "r"]);
        let est = estimate_bytes(&fails(dir.path(), &refused));
        let mut run = args.clone();
        run.extend(["--out", "o", "--force"]);
        let (peak, ok) = peak_rss(dir.path(), &run);
        assert!(ok, "{what}: the run failed");
        assert!(est >= peak, "{what}: estimated {est} B, peak {peak} B");
        assert!(
            est < 20 * peak.max(50_000_000),
            "{what}: estimate {est} B far above the peak {peak} B"
        );
    }
}

#[test]
fn meaning_is_checked_edited_configs_and_scenes_non_finite_numbers_and_one_sample_errors() {
    let dir = tmp();
    ok(dir.path(), &["train", "--episodes", "30", "--out", "t"]);
    ok(dir.path(), &["eval", "--q", "t/q_table.json"]);
    let cfg = dir.path().join("t/config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    let edited = text
        .replace("cells_x = 5", "cells_x = 6")
        .replace("p_slip = 0.1", "p_slip = 0.2");
    assert_ne!(edited, text);
    std::fs::write(&cfg, edited).unwrap();
    let err = fails(dir.path(), &["eval", "--q", "t/q_table.json"]);
    assert!(
        err.contains("2 keys differ")
            && err.contains("grid.cells_x (trained 5, now 6)")
            && err.contains("updown.p_slip (trained 0.1, now 0.2)"),
        "{err}"
    );
    // A scene file edited after training is named too, though config.toml is unchanged.
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/scenes");
    for f in ["corridor.toml", "corridor.geojson"] {
        std::fs::copy(format!("{scenes}/{f}"), dir.path().join(f)).unwrap();
    }
    ok(
        dir.path(),
        &[
            "train",
            "--config",
            "corridor.toml",
            "--algo",
            "mdp",
            "--episodes",
            "5",
            "--out",
            "c",
        ],
    );
    ok(dir.path(), &["eval", "--q", "c/q_table.json"]);
    let g = dir.path().join("corridor.geojson");
    let text = std::fs::read_to_string(&g).unwrap();
    std::fs::write(&g, format!("{text}\n")).unwrap();
    let err = fails(dir.path(), &["eval", "--q", "c/q_table.json"]);
    assert!(err.contains("scene.file (content"), "{err}");

    // No non-finite number with exit 0: far coordinates are refused, readable.
    let err = fails(
        dir.path(),
        &["pathloss", "--uav", "0,0,1e300", "--ground", "0,0,0"],
    );
    assert!(
        err.contains("1e300") && err.contains("allowed -1e6 to 1e6"),
        "{err}"
    );
    let err = fails(
        dir.path(),
        &["map", "--resolution-m", "1e308", "--out", "m"],
    );
    assert!(
        err.contains("--resolution-m 1e308") && !err.contains("0000000000"),
        "{err}"
    );
    // One draw estimates no error.
    let out: serde_json::Value =
        serde_json::from_str(&ok(dir.path(), &["link", "capacity", "--trials", "1"])).unwrap();
    for row in out["rows"].as_array().unwrap() {
        assert!(
            row["std_error"].is_null() && row["outage_ci95"].is_null(),
            "{row}"
        );
    }
    let out: serde_json::Value =
        serde_json::from_str(&ok(dir.path(), &["link", "capacity", "--trials", "200"])).unwrap();
    assert!(out["rows"][0]["std_error"].as_f64().unwrap() > 0.0);
}
