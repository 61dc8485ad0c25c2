//! `aru sweep`: shards merge into the unsharded table byte for byte, a sweep killed with
//! SIGKILL resumes into the same table, the thread count does not change a record, malformed
//! specs and foreign records are refused, missing runs are listed, claims of dead processes
//! are taken over (empty ones, reused pids, the resuming process's own pid), live ones waited
//! for, a sweep that stops with runs left fails; sweep directories follow the rules of every
//! `--out` and hold one spec; the Slurm scripts and the report are written, and the values of
//! `--time` and `--partition` are checked before they reach them.

use super::common::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const SPEC: &str = "seed = 3\nseeds = 3\nset = [\"rl.episodes=120\", \"rl.eval_every=40\"]\n\
[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"sarsa\", \"mdp\"]\n\
[[axis]]\nkeys = [\"grid.cells_x\", \"grid.cells_y\"]\nvalues = [[3, 3], [4, 4]]\n";

fn write(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

fn merged(dir: &Path, dirs: &[&str], out: &str) -> String {
    let mut args = vec!["sweep", "merge"];
    args.extend(dirs);
    args.extend(["--out", out, "--no-times"]);
    ok(dir, &args);
    std::fs::read_to_string(dir.join(out)).unwrap()
}

/// The records of a directory with the wall-clock fields removed, by file name.
fn records(dir: &Path) -> Vec<(String, serde_json::Value)> {
    let mut out: Vec<(String, serde_json::Value)> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let mut v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            let o = v["summary"].as_object_mut().unwrap();
            o.remove("wall_time_s");
            o.remove("policy_time_s");
            (p.file_name().unwrap().to_string_lossy().into_owned(), v)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn shards_merge_into_the_unsharded_table_and_threads_do_not_matter() {
    let d = tmp();
    let p = d.path();
    let spec = write(p, "s.toml", SPEC);
    ok(p, &["sweep", "run", &spec, "--out", "all", "--jobs", "2"]);
    ok(p, &["sweep", "run", &spec, "--out", "one", "--jobs", "1"]);
    ok(p, &["sweep", "run", &spec, "--out", "k0", "--shard", "0/2"]);
    ok(p, &["sweep", "run", &spec, "--out", "k1", "--shard", "1/2"]);
    let whole = merged(p, &["all"], "all.csv");
    // 3 methods x 2 sizes x 3 seeds, a header and one line per run.
    assert_eq!(whole.lines().count(), 1 + 18, "{whole}");
    assert!(
        whole.starts_with("run_id,rl.algo,grid.cells_x,grid.cells_y,seed_index,seed,method,"),
        "{whole}"
    );
    assert_eq!(merged(p, &["k0", "k1"], "shards.csv"), whole);
    // J = 1 and J = 2 give the same records (wall-clock fields aside).
    let (a, b) = (records(&p.join("all")), records(&p.join("one")));
    assert_eq!(a.len(), 18);
    assert_eq!(a, b);
    // The shards split the runs: neither empty, together all.
    let (n0, n1) = (records(&p.join("k0")).len(), records(&p.join("k1")).len());
    assert_eq!((n0, n1), (9, 9));
    // Seeds are the sweep seed plus the seed index, for every point.
    for (_, r) in &a {
        assert_eq!(
            r["summary"]["seed"].as_u64().unwrap(),
            3 + r["seed_index"].as_u64().unwrap()
        );
    }
    // Running again does nothing and changes nothing.
    let again = ok(p, &["sweep", "run", &spec, "--out", "all"]);
    assert!(again.contains(": 0 runs done"), "{again}");
    assert!(again.contains("18 already complete"), "{again}");
    assert_eq!(merged(p, &["all"], "again.csv"), whole);
}

#[test]
fn a_sweep_killed_mid_way_resumes_into_the_same_table() {
    let d = tmp();
    let p = d.path();
    // 40 runs of 3000 episodes on one thread: a few seconds, killed after the first records.
    let spec = write(
        p,
        "k.toml",
        "seeds = 20\nset = [\"rl.episodes=3000\", \"rl.eval_every=0\"]\n[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"sarsa\"]\n",
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_aru"))
        .args(["sweep", "run", &spec, "--out", "killed", "--jobs", "1"])
        .current_dir(p)
        .spawn()
        .unwrap();
    let runs = p.join("killed").join("runs");
    let t0 = Instant::now();
    let count = || {
        std::fs::read_dir(&runs)
            .map(|r| {
                r.filter(|e| {
                    e.as_ref()
                        .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "json"))
                })
                .count()
            })
            .unwrap_or(0)
    };
    while count() < 3 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let at_kill = count();
    assert!(
        (3..40).contains(&at_kill),
        "killed with {at_kill} of 40 records: the test needs a sweep still running"
    );
    let out = ok(
        p,
        &["sweep", "run", &spec, "--out", "killed", "--jobs", "2"],
    );
    assert!(out.contains("40 of 40 runs of the sweep complete"), "{out}");
    ok(p, &["sweep", "run", &spec, "--out", "clean", "--jobs", "2"]);
    assert_eq!(
        merged(p, &["killed"], "killed.csv"),
        merged(p, &["clean"], "clean.csv")
    );
}

#[test]
fn malformed_specs_are_refused_naming_the_spec_axis_and_key() {
    let d = tmp();
    let p = d.path();
    let cases: [(&str, &[&str]); 7] = [
        (
            "seeds = 2\nsed = 4\n",
            &[
                "sweep spec bad.toml",
                "unknown key `sed` (line 2)",
                "did you mean `seed`?",
            ],
        ),
        (
            "[[axis]]\nkey = \"rl.gamma\"\nvalues = []\n",
            &["axis 0 (`rl.gamma`) has no values"],
        ),
        (
            "[[axis]]\nkeys = [\"grid.cells_x\", \"grid.cells_y\"]\nvalues = [[5, 5], [6]]\n",
            &["axis 0", "value 1 = [6]", "rows of 2 values"],
        ),
        (
            "[[axis]]\nkey = \"rl.gama\"\nvalues = [0.5]\n",
            &["unknown key `gama` in [rl]", "did you mean `rl.gamma`?"],
        ),
        (
            "[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5, 1.5]\n",
            &["rl.gamma", "point 1 [rl.gamma = 1.5]"],
        ),
        ("set = [\"grid.cells_x=0\"]\n", &["grid.cells_x"]),
        (
            "config = \"nope.toml\"\n",
            &["config = \"nope.toml\": cannot read"],
        ),
    ];
    for (text, wants) in cases {
        let spec = write(p, "bad.toml", text);
        let e = fails(p, &["sweep", "run", &spec, "--out", "o"]);
        for w in wants {
            assert!(e.contains(w), "spec {text:?}: {w:?} not in:\n{e}");
        }
        assert!(!p.join("o").join("runs").exists(), "nothing runs: {text:?}");
    }
    let e = fails(
        p,
        &["sweep", "run", "bad.toml", "--out", "o", "--shard", "2/2"],
    );
    assert!(e.contains("0-based"), "{e}");
    let e = fails(
        p,
        &[
            "--set",
            "rl.gamma=0.5",
            "sweep",
            "run",
            "bad.toml",
            "--out",
            "o",
        ],
    );
    assert!(e.contains("no --config or --set"), "{e}");
}

#[test]
fn other_sweeps_records_are_refused_and_missing_runs_listed() {
    let d = tmp();
    let p = d.path();
    let a = write(p, "a.toml", SPEC);
    let b = write(p, "b.toml", &SPEC.replace("seed = 3", "seed = 4"));
    ok(p, &["sweep", "run", &a, "--out", "A", "--shard", "0/3"]);
    // Another spec into the same directory is refused.
    let e = fails(p, &["sweep", "run", &b, "--out", "A"]);
    assert!(e.contains("not this spec's sweep"), "{e}");
    // Missing runs are listed (6 of 18 ran), the table refused unless allowed.
    let e = fails(p, &["sweep", "merge", "A", "--out", "m.csv"]);
    assert!(e.contains("12 of 18 runs have no record"), "{e}");
    assert!(!p.join("m.csv").exists());
    ok(
        p,
        &["sweep", "merge", "A", "--out", "m.csv", "--allow-missing"],
    );
    assert_eq!(
        std::fs::read_to_string(p.join("m.csv"))
            .unwrap()
            .lines()
            .count(),
        7
    );
    // A record of another sweep in the directory is refused by merge.
    ok(p, &["sweep", "run", &b, "--out", "B", "--shard", "0/18"]);
    let rec = std::fs::read_dir(p.join("B/runs"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::copy(&rec, p.join("A/runs").join(rec.file_name().unwrap())).unwrap();
    let e = fails(
        p,
        &["sweep", "merge", "A", "--out", "m2.csv", "--allow-missing"],
    );
    assert!(e.contains("a record of sweep"), "{e}");
    // Two directories of different sweeps are refused.
    std::fs::remove_file(p.join("A/runs").join(rec.file_name().unwrap())).unwrap();
    let e = fails(
        p,
        &[
            "sweep",
            "merge",
            "A",
            "B",
            "--out",
            "m3.csv",
            "--allow-missing",
        ],
    );
    assert!(
        e.contains("records of different sweeps cannot be merged"),
        "{e}"
    );
}

#[test]
fn claims_of_dead_processes_are_taken_over_and_live_ones_left() {
    let d = tmp();
    let p = d.path();
    let spec = write(p, "s.toml", SPEC);
    ok(p, &["sweep", "slurm", &spec, "--shards", "3", "--out", "S"]);
    // Every run's id, from a merge of nothing.
    ok(
        p,
        &["sweep", "merge", "S", "--out", "ids.csv", "--allow-missing"],
    );
    let e = fails(p, &["sweep", "merge", "S", "--out", "ids.csv"]);
    let ids: Vec<String> = e
        .split(": ")
        .nth(2)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .split(", ")
        .map(|s| s.trim().to_string())
        .collect();
    assert!(ids.len() >= 2, "{e}");
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    // A dead pid on this host, and this test's own (live) pid.
    std::fs::write(
        p.join("S/claims").join(&ids[0]),
        format!("{} 999999999\n", host.trim()),
    )
    .unwrap();
    std::fs::write(
        p.join("S/claims").join(&ids[1]),
        format!("{} {}\n", host.trim(), std::process::id()),
    )
    .unwrap();
    // The live pid's claim (an older aru's format, without a start time) cannot be told from
    // a reused pid: it is left, and the sweep stops with a run left, non-zero, saying how to
    // go on.
    let o = aru_in(p, &["sweep", "run", &spec, "--out", "S"]);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(1), "{out}{err}");
    assert!(out.contains("17 runs done"), "{out}");
    assert!(out.contains("1 left to other processes"), "{out}");
    assert!(
        err.contains("stopped with 1 of its 18 runs left") && err.contains("--steal-claims"),
        "{err}"
    );
    assert!(p.join("S/runs").join(format!("{}.json", ids[0])).exists());
    assert!(!p.join("S/runs").join(format!("{}.json", ids[1])).exists());
    let out = ok(p, &["sweep", "run", &spec, "--out", "S", "--steal-claims"]);
    assert!(out.contains("18 of 18 runs of the sweep complete"), "{out}");
}

#[test]
fn two_processes_on_one_directory_share_the_runs() {
    let d = tmp();
    let p = d.path();
    let spec = write(
        p,
        "t.toml",
        "seeds = 30\nset = [\"rl.episodes=1500\", \"rl.eval_every=0\"]\n[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"sarsa\"]\n",
    );
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_aru"))
            .args(["sweep", "run", &spec, "--out", "both", "--jobs", "1"])
            .current_dir(p)
            .output()
            .unwrap()
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(spawn);
        let b = s.spawn(spawn);
        (a.join().unwrap(), b.join().unwrap())
    });
    let done = |o: &std::process::Output| -> usize {
        let t = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{t}");
        t.split(": ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    // Every run done once, by one of the two; nothing left, nothing twice.
    assert_eq!(done(&a) + done(&b), 60);
    ok(p, &["sweep", "run", &spec, "--out", "alone", "--jobs", "2"]);
    assert_eq!(
        merged(p, &["both"], "both.csv"),
        merged(p, &["alone"], "alone.csv")
    );
}

#[test]
fn the_slurm_scripts_and_the_report_are_written() {
    let d = tmp();
    let p = d.path();
    let spec = write(p, "s.toml", SPEC);
    ok(
        p,
        &[
            "sweep", "slurm", &spec, "--shards", "3", "--out", "S", "--jobs", "2",
        ],
    );
    let array = std::fs::read_to_string(p.join("S/array.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=0-2\n"), "{array}");
    assert!(
        array.contains("--shard \"${SLURM_ARRAY_TASK_ID}/3\""),
        "{array}"
    );
    assert!(array.contains("#SBATCH --cpus-per-task=2\n"), "{array}");
    let spec_abs = std::fs::canonicalize(p.join("s.toml")).unwrap();
    assert!(
        array.contains(&format!("'{}'", spec_abs.display())),
        "{array}"
    );
    assert!(array.contains(env!("CARGO_BIN_EXE_aru")), "{array}");
    let submit = std::fs::read_to_string(p.join("S/submit.sh")).unwrap();
    assert!(
        submit.contains("--dependency=afterok:\"$array\" merge.sbatch"),
        "{submit}"
    );
    let merge = std::fs::read_to_string(p.join("S/merge.sbatch")).unwrap();
    assert!(merge.contains("sweep merge"), "{merge}");
    // The array's command, run by hand for each task id, completes the sweep.
    for k in 0..3 {
        ok(
            p,
            &[
                "sweep",
                "run",
                &spec,
                "--out",
                "S",
                "--shard",
                &format!("{k}/3"),
            ],
        );
    }
    let out = ok(p, &["sweep", "report", "S"]);
    assert!(out.contains("claims testable"), "{out}");
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.join("S/report/claims.json")).unwrap())
            .unwrap();
    let cs = claims["claims"].as_array().unwrap();
    // The one rule set of aru reproduce, every claim listed.
    assert_eq!(cs.len(), 12);
    let verdict = |id: &str| {
        cs.iter()
            .find(|c| c["id"] == id)
            .map(|c| c["verdict"].clone())
            .unwrap()
    };
    // Methods and a size axis: the size claims are decided; the reward form is not on an axis,
    // and the DP scene is aru reproduce's alone.
    assert_ne!(verdict("mdp-small"), "not testable here");
    assert_eq!(verdict("inverse-sigmoid"), "not testable here");
    assert_eq!(verdict("radio-decides"), "not testable here");
    for f in [
        "report.html",
        "greedy_return_vs_grid_cells_x.png",
        "success_vs_grid_cells_x.svg",
    ] {
        assert!(p.join("S/report").join(f).is_file(), "{f}");
    }
}

/// `aru reproduce` is its built-in sweeps: each part's table in sweeps/PART equals, byte for
/// byte, what `aru sweep run reproduce-quick:PART` and `aru sweep merge --no-times` give (the
/// same spec hash, run ids, seeds and numbers; the records cross JSON, so a float that did
/// not read back exactly would show); the printed spec, saved as a file beside the city's
/// scene, is the same sweep.
#[test]
fn reproduce_parts_are_the_builtin_sweeps_byte_for_byte() {
    let d = tmp();
    let p = d.path();
    ok(p, &["reproduce", "--quick", "--out", "r"]);
    for part in ["city", "paper-rule", "updown"] {
        let name = format!("reproduce-quick:{part}");
        let out = format!("s-{part}");
        ok(p, &["sweep", "run", &name, "--out", &out, "--jobs", "2"]);
        let table = merged(p, &[&out], &format!("{part}.csv"));
        let from_reproduce =
            std::fs::read_to_string(p.join(format!("r/sweeps/{part}/runs.csv"))).unwrap();
        assert_eq!(table, from_reproduce, "{part}: the tables differ");
        assert!(table.lines().count() > 6, "{part}: {table}");
        assert_eq!(
            std::fs::read_to_string(p.join(format!("{out}/sweep.toml"))).unwrap(),
            std::fs::read_to_string(p.join(format!("r/sweeps/{part}/sweep.toml"))).unwrap(),
            "{part}: the resolved specs differ"
        );
    }
    // The printed spec as the user's own file: its scene.file is relative to the spec.
    let spec = ok(p, &["sweep", "spec", "reproduce-quick:city"]);
    assert!(
        spec.contains("file = \"examples/scenes/city.geojson\""),
        "{spec}"
    );
    std::fs::create_dir_all(p.join("mine/examples/scenes")).unwrap();
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/scenes/city.geojson"
        ),
        p.join("mine/examples/scenes/city.geojson"),
    )
    .unwrap();
    std::fs::write(p.join("mine/city.toml"), &spec).unwrap();
    ok(p, &["sweep", "run", "mine/city.toml", "--out", "s-mine"]);
    assert_eq!(
        merged(p, &["s-mine"], "mine.csv"),
        std::fs::read_to_string(p.join("r/sweeps/city/runs.csv")).unwrap()
    );
    // Without the scene beside it, the spec is refused naming the key and the path.
    std::fs::write(p.join("lost.toml"), &spec).unwrap();
    let err = fails(p, &["sweep", "run", "lost.toml", "--out", "s-lost"]);
    assert!(
        err.contains("scene.file") && err.contains("examples/scenes/city.geojson"),
        "{err}"
    );
    // An unknown part names the parts.
    let err = fails(p, &["sweep", "run", "reproduce:nope", "--out", "x"]);
    assert!(err.contains("size-tuned") && err.contains("hint:"), "{err}");
    // The list names every part with both names.
    let list = ok(p, &["sweep", "list"]);
    for part in [
        "main",
        "gamma",
        "size-table-i",
        "size-tuned",
        "literal",
        "paper-rule",
        "updown",
        "city",
    ] {
        assert!(list.contains(&format!("reproduce:{part} ")), "{list}");
        assert!(list.contains(&format!("reproduce-quick:{part} ")), "{list}");
    }
    // The report's sweep claims carry the study's claim ids.
    let c: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(p.join("r/sweeps/city/claims.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(c["claims"][0]["id"], "mdp-small");
}

/// Every run id of the sweep in `S` (from the missing runs a merge lists).
fn run_ids(p: &Path, s: &str) -> Vec<String> {
    let e = fails(p, &["sweep", "merge", s, "--out", "ids.csv"]);
    e.split(": ")
        .nth(2)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .split(", ")
        .map(|s| s.trim().to_string())
        .collect()
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .to_string()
}

fn boot_id() -> String {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .unwrap()
        .trim()
        .to_string()
}

/// Field 22 of /proc/PID/stat: the start time in clock ticks after boot.
fn start_time(pid: u32) -> String {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let after = &stat[stat.rfind(')').unwrap() + 1..];
    after.split_whitespace().nth(19).unwrap().to_string()
}

fn complete(p: &Path, s: &str) -> usize {
    std::fs::read_dir(p.join(s).join("runs")).unwrap().count()
}

#[test]
fn empty_reused_and_own_pid_claims_are_stale_and_live_ones_are_waited_for() {
    let d = tmp();
    let p = d.path();
    let spec = write(p, "s.toml", SPEC);
    ok(p, &["sweep", "slurm", &spec, "--shards", "1", "--out", "S"]);
    let ids = run_ids(p, "S");
    assert_eq!(ids.len(), 18);
    let claim = |id: &str, text: &str| std::fs::write(p.join("S/claims").join(id), text).unwrap();
    // A full disk or a kill between create and write: an empty claim.
    claim(&ids[0], "");
    // Unreadable as a claim.
    claim(&ids[1], "\u{0}garbage");
    // This test's pid, which is alive, but with another start time: a reused pid.
    claim(
        &ids[2],
        &format!("{} {} 1 {}\n", host(), std::process::id(), boot_id()),
    );
    // The pid of the resuming process itself (the shell's, which `exec` passes on to aru).
    let aru = env!("CARGO_BIN_EXE_aru");
    let script = format!(
        "printf '%s %s\\n' \"$(cat /proc/sys/kernel/hostname)\" $$ > S/claims/{}; exec '{aru}' sweep run {spec} --out S",
        ids[3]
    );
    let o = Command::new("sh")
        .args(["-c", &script])
        .current_dir(p)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("18 runs done"), "{out}");
    assert!(out.contains("18 of 18 runs of the sweep complete"), "{out}");
    assert_eq!(std::fs::read_dir(p.join("S/claims")).unwrap().count(), 0);

    // A live process of this host holds a run: the sweep waits for it, and takes the run over
    // when it ends without a record.
    ok(p, &["sweep", "slurm", &spec, "--shards", "1", "--out", "L"]);
    let mut holder = Command::new("sleep").arg("2").spawn().unwrap();
    std::fs::write(
        p.join("L/claims").join(&ids[5]),
        format!(
            "{} {} {} {}\n",
            host(),
            holder.id(),
            start_time(holder.id()),
            boot_id()
        ),
    )
    .unwrap();
    let t0 = Instant::now();
    let o = aru_in(p, &["sweep", "run", &spec, "--out", "L"]);
    let _ = holder.kill();
    let _ = holder.wait();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{out}{err}");
    assert!(err.contains("waiting for 1 runs"), "{err}");
    assert!(out.contains("18 of 18 runs of the sweep complete"), "{out}");
    assert!(t0.elapsed() >= Duration::from_millis(1500), "it waited");
}

#[test]
fn a_sweep_stopped_with_runs_left_fails_and_says_how_to_go_on() {
    let d = tmp();
    let p = d.path();
    let spec = write(p, "s.toml", SPEC);
    ok(p, &["sweep", "slurm", &spec, "--shards", "2", "--out", "S"]);
    let ids = run_ids(p, "S");
    // A claim of a process on another host: this one cannot tell whether it lives.
    let elsewhere = format!("node-17 4242 99 {}\n", boot_id());
    for id in &ids {
        std::fs::write(p.join("S/claims").join(id), &elsewhere).unwrap();
    }
    let o = aru_in(p, &["sweep", "run", &spec, "--out", "S", "--shard", "1/2"]);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(1), "{out}{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.contains("0 runs done"), "{out}");
    assert!(
        err.contains("stopped with 9 of its 9 runs left") && err.contains("node-17 4242"),
        "{err}"
    );
    assert!(
        err.contains("hint: run `aru sweep run s.toml --out S --shard 1/2` again")
            && err.contains("--steal-claims"),
        "{err}"
    );
    assert_eq!(complete(p, "S"), 0);
    ok(
        p,
        &[
            "sweep",
            "run",
            &spec,
            "--out",
            "S",
            "--shard",
            "1/2",
            "--steal-claims",
        ],
    );
    assert_eq!(complete(p, "S"), 9);
}

#[test]
fn sweep_directories_follow_the_rules_of_every_out() {
    let d = tmp();
    let p = d.path();
    let spec = write(p, "s.toml", SPEC);
    std::os::unix::fs::symlink("/", p.join("to-root")).unwrap();
    std::fs::create_dir(p.join("paper")).unwrap();
    std::fs::write(p.join("paper/draft.tex"), "keep me").unwrap();
    ok(p, &["train", "--episodes", "10", "--out", "trained"]);
    let before_trained = std::fs::read_dir(p.join("trained")).unwrap().count();
    for (out, what) in [
        (".", "contains the current directory"),
        ("..", "contains the current directory"),
        ("to-root", "is the filesystem root"),
        ("/", "is the filesystem root"),
        ("paper", "not a sweep directory"),
        ("trained", "not a sweep directory"),
        ("s.toml", "not a directory"),
    ] {
        for cmd in [
            vec!["sweep", "run", &spec, "--out", out],
            vec!["sweep", "slurm", &spec, "--shards", "2", "--out", out],
        ] {
            let e = fails(p, &cmd);
            assert!(e.contains(what) && e.contains("hint:"), "{cmd:?}: {e}");
        }
    }
    assert_eq!(
        std::fs::read_to_string(p.join("paper/draft.tex")).unwrap(),
        "keep me"
    );
    assert_eq!(std::fs::read_dir(p.join("paper")).unwrap().count(), 1);
    assert_eq!(
        std::fs::read_dir(p.join("trained")).unwrap().count(),
        before_trained
    );
    assert!(!p.join("sweep.toml").exists() && !p.join("runs").exists());
    // A sweep directory's runs/ or claims/ may not lead out of it.
    std::fs::create_dir_all(p.join("elsewhere")).unwrap();
    ok(p, &["sweep", "slurm", &spec, "--shards", "2", "--out", "S"]);
    std::fs::remove_dir(p.join("S/runs")).unwrap();
    std::os::unix::fs::symlink(p.join("elsewhere"), p.join("S/runs")).unwrap();
    let e = fails(p, &["sweep", "run", &spec, "--out", "S"]);
    assert!(e.contains("runs is a symbolic link"), "{e}");
    assert_eq!(std::fs::read_dir(p.join("elsewhere")).unwrap().count(), 0);
    // An empty directory is fine, and so is a link to one (it is followed).
    std::fs::create_dir(p.join("empty")).unwrap();
    std::os::unix::fs::symlink(p.join("empty"), p.join("to-empty")).unwrap();
    ok(p, &["sweep", "run", &spec, "--out", "to-empty"]);
    assert_eq!(complete(p, "empty"), 18);
}

#[test]
fn two_specs_started_on_one_new_directory_one_wins_whole() {
    let d = tmp();
    let p = d.path();
    let a = write(
        p,
        "a.toml",
        "seeds = 2\nset = [\"rl.episodes=20\", \"rl.eval_every=0\"]\n[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"sarsa\"]\n",
    );
    let b = write(
        p,
        "b.toml",
        "seeds = 2\nset = [\"rl.episodes=30\", \"rl.eval_every=0\"]\n[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"sarsa\"]\n",
    );
    // Started together, many times (the race is a moment wide): exactly one spec takes each
    // directory, and the other is refused naming the winner's sweep.
    for i in 0..40 {
        let out = format!("S{i}");
        let spawn = |spec: &str| {
            Command::new(env!("CARGO_BIN_EXE_aru"))
                .args(["sweep", "run", spec, "--out", &out, "--jobs", "1"])
                .current_dir(p)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (x, y) = (spawn(&a), spawn(&b));
        let (x, y) = (x.wait_with_output().unwrap(), y.wait_with_output().unwrap());
        assert!(
            x.status.success() != y.status.success(),
            "{out}: both or neither ran: {}{}",
            String::from_utf8_lossy(&x.stderr),
            String::from_utf8_lossy(&y.stderr)
        );
        let loser = if x.status.success() { &y } else { &x };
        let e = String::from_utf8_lossy(&loser.stderr);
        assert!(e.contains("(its sweep.toml), not this spec's sweep"), "{e}");
        // The directory is the winner's, whole: its table merges.
        ok(p, &["sweep", "merge", &out, "--out", &format!("{out}.csv")]);
    }
}

#[test]
fn slurm_time_and_partition_are_checked_before_they_reach_the_script() {
    let d = tmp();
    let p = d.path();
    let spec = write(p, "s.toml", SPEC);
    for bad in [
        "1:00:00\ntouch pwned",
        "1:00;id",
        "$(id)",
        "`id`",
        "02:00:00 --mem=1",
        "1-2-3",
        "1:2:3:4",
        "",
    ] {
        let e = fails(
            p,
            &[
                "sweep", "slurm", &spec, "--shards", "2", "--out", "T", "--time", bad,
            ],
        );
        assert!(
            e.contains("--time") && e.contains("HOURS:MINUTES:SECONDS") && e.contains("hint:"),
            "{bad:?}: {e}"
        );
        assert_eq!(e.lines().count(), 2, "one line and a hint: {e}");
    }
    for bad in ["a\nb", "x;id", "$(id)", "a b", "a,,b", "", "p'q", "x\"y"] {
        let e = fails(
            p,
            &[
                "sweep",
                "slurm",
                &spec,
                "--shards",
                "2",
                "--out",
                "T",
                "--partition",
                bad,
            ],
        );
        assert!(
            e.contains("--partition") && e.contains("letters, digits"),
            "{bad:?}: {e}"
        );
    }
    assert!(!p.join("T").exists(), "refused before any file is written");
    assert!(!p.join("pwned").exists());
    // A path #SBATCH --output cannot carry.
    for out in ["a b", "a\nb", "50%"] {
        let e = fails(p, &["sweep", "slurm", &spec, "--shards", "2", "--out", out]);
        assert!(e.contains("#SBATCH line"), "{out:?}: {e}");
        assert!(!p.join(out).exists(), "{out:?}");
    }
    for (time, part) in [
        ("02:00:00", "short,long"),
        ("30", "gpu_a100.x-1"),
        ("1-12", "c"),
        ("1-12:30:00", "c"),
        ("UNLIMITED", "c"),
    ] {
        ok(
            p,
            &[
                "sweep",
                "slurm",
                &spec,
                "--shards",
                "2",
                "--out",
                "T",
                "--time",
                time,
                "--partition",
                part,
            ],
        );
        let array = std::fs::read_to_string(p.join("T/array.sbatch")).unwrap();
        assert!(
            array.contains(&format!(
                "\n#SBATCH --time={time}\n#SBATCH --partition={part}\n"
            )),
            "{array}"
        );
    }
}
