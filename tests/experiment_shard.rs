//! `selfother experiment --shard K/N` and `selfother experiment merge`: the smoke suite (one
//! trial per condition, on the test split) run whole and as three shards and merged gives the
//! whole run's table and JSON (but for the wall times); merge refuses the files of another
//! run, a shard twice, one missing, a file that is not a run's JSON; and the Slurm job array
//! of `scripts/slurm/experiment.sbatch`, under an array task's environment set by hand and on
//! a single-node Slurm of the test's own (root, Debian's slurmctld, slurmd and munge:
//! otherwise SKIPPED).

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use serde_json::Value;
use support::{run_selfother as selfother, Proc};

/// The suite every run here slices: the smoke suite, a trial per condition (6).
const SMOKE: [&str; 7] = [
    "experiment",
    "--suite",
    "smoke",
    "--trials",
    "1",
    "--split",
    "test",
];

/// A fresh directory for `name`.
fn fresh(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("experiment_shard")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(out: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `selfother ARGS`, which must succeed; its standard output.
fn ok(args: &[&str]) -> String {
    let out = selfother(args);
    assert!(out.status.success(), "selfother {args:?}:\n{}", text(&out));
    String::from_utf8(out.stdout).unwrap()
}

/// `selfother ARGS`, which must fail; its standard error.
fn refused(args: &[&str]) -> String {
    let out = selfother(args);
    assert!(!out.status.success(), "selfother {args:?}:\n{}", text(&out));
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The smoke suite's arguments with `extra` (the time limit, the shard) and `--json json`.
fn smoke_args<'a>(extra: &[&'a str], json: &'a Path) -> Vec<&'a str> {
    let mut args = SMOKE.to_vec();
    args.extend(extra);
    args.extend(["--json", json.to_str().unwrap()]);
    args
}

/// The smoke suite with `extra`, the JSON at `json`; what it printed.
fn smoke(extra: &[&str], json: &Path) -> String {
    ok(&smoke_args(extra, json))
}

/// `selfother ARGS` started, not waited for.
fn start(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_selfother"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// What a started `selfother` printed, once it has succeeded.
fn finished(child: std::process::Child) -> String {
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    String::from_utf8(out.stdout).unwrap()
}

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// A run's JSON without what each run measures for itself: the trials' `wall_s` and the
/// rows' `mean_wall_s`.
fn without_wall(mut v: Value) -> Value {
    for row in v["rows"].as_array_mut().unwrap() {
        row.as_object_mut().unwrap().remove("mean_wall_s").unwrap();
        for t in row["results"].as_array_mut().unwrap() {
            t.as_object_mut().unwrap().remove("wall_s").unwrap();
        }
    }
    v
}

/// What a run printed but for its line of counts and times (`6 trials, 130 s of sim time in
/// 41 s wall …`).
fn table(stdout: &str) -> String {
    let counts = |line: &str| {
        line.split_once(" trials, ")
            .is_some_and(|(n, _)| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()))
    };
    let lines: Vec<&str> = stdout.lines().filter(|l| !counts(l)).collect();
    lines.join("\n")
}

/// Long enough for the robot, the human and the static room to decide (at 20 s).
const LONG_S: &str = "21";
/// Long enough for a trial to run, not to decide: the runs that test the plumbing.
const SHORT_S: &str = "1";

/// The whole smoke suite at [`SHORT_S`] (2 trials at a time), run once for the tests that
/// compare their merged shards with it: its output and JSON.
fn whole_short() -> &'static (String, Value) {
    static WHOLE: OnceLock<(String, Value)> = OnceLock::new();
    WHOLE.get_or_init(|| {
        let json = fresh("whole-short").join("whole.json");
        let out = smoke(&["--max-duration", SHORT_S, "--jobs", "2"], &json);
        (out, read_json(&json))
    })
}

/// The merge of `files` (with `--json` to `json`) against the whole run (`whole`: its output
/// and JSON): the same table and the same JSON, wall times aside.
fn assert_merges_to(files: &[PathBuf], json: &Path, whole: &(String, Value)) {
    let mut args = vec!["experiment", "merge"];
    args.extend(files.iter().map(|f| f.to_str().unwrap()));
    args.extend(["--json", json.to_str().unwrap()]);
    let merged_out = ok(&args);
    assert_eq!(table(&merged_out), table(&whole.0));
    assert_eq!(without_wall(read_json(json)), without_wall(whole.1.clone()));
}

#[test]
fn three_shards_merge_into_the_whole_run() {
    let dir = fresh("three");
    // All at once: the whole run 2 trials at a time, each shard 1.
    let whole_json = dir.join("whole.json");
    let whole = start(&smoke_args(
        &["--max-duration", LONG_S, "--jobs", "2"],
        &whole_json,
    ));
    let shards: Vec<(String, PathBuf, std::process::Child)> = (1..=3)
        .map(|k| {
            let json = dir.join(format!("shard-{k}.json"));
            let shard = format!("{k}/3");
            let extra = ["--max-duration", LONG_S, "--jobs", "1", "--shard", &shard];
            let child = start(&smoke_args(&extra, &json));
            (shard, json, child)
        })
        .collect();
    let mut files = Vec::new();
    let mut trials = 0;
    for (k, (shard, json, child)) in (1..).zip(shards) {
        let out = finished(child);
        assert!(
            out.contains("\n2 trials, ") && out.contains(&format!("shard {shard} of 6 trials")),
            "{out}"
        );
        let v = read_json(&json);
        assert_eq!(v["run"]["shard"], shard.as_str());
        assert_eq!(v["run"]["suite"], "smoke");
        assert_eq!(v["run"]["suite_trials"], 6);
        assert_eq!(v["run"]["job_indices"], serde_json::json!([k - 1, k + 2]));
        let rows = v["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 2, "a shard has the rows it ran trials of: {v}");
        trials += rows
            .iter()
            .map(|r| r["trials"].as_u64().unwrap())
            .sum::<u64>();
        files.push(json);
    }
    assert_eq!(trials, 6);
    let whole = (finished(whole), read_json(&whole_json));
    files.reverse();
    assert_merges_to(&files, &dir.join("merged.json"), &whole);
    let json = &whole.1;
    assert_eq!(json["run"]["shard"], "1/1");
    assert_eq!(
        json["run"]["job_indices"],
        serde_json::json!([0, 1, 2, 3, 4, 5])
    );
    assert_eq!(json["rows"].as_array().unwrap().len(), 6);
    let decided: u64 = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["self"].as_u64().unwrap() + r["other"].as_u64().unwrap())
        .sum();
    assert!(
        decided >= 3,
        "most trials decide in {LONG_S} s: {}",
        whole.0
    );
    // A whole run is the one shard of itself.
    assert_merges_to(&[whole_json], &dir.join("again.json"), &whole);
}

#[test]
fn merge_refuses_files_that_are_not_the_shards_of_one_run() {
    let dir = fresh("refused");
    let shard = |name: &str, k: &str, extra: &[&str]| {
        let json = dir.join(name);
        let mut args = vec!["--max-duration", "0.2", "--jobs", "2", "--shard", k];
        args.extend(extra);
        smoke(&args, &json);
        json.to_str().unwrap().to_owned()
    };
    let one = shard("one.json", "1/2", &[]);
    let two = shard("two.json", "2/2", &[]);
    let paper = shard("paper.json", "2/2", &["--rules", "paper"]);
    let of3 = shard("of3.json", "2/3", &[]);
    let merge = |files: &[&str]| {
        let mut args = vec!["experiment", "merge"];
        args.extend(files);
        refused(&args)
    };
    let e = merge(&[&one, &paper]);
    assert!(
        e.contains(&format!(
            "{paper}: not a shard of the run {one} is from: its config_sha256 is"
        )),
        "{e}"
    );
    let e = merge(&[&one, &of3]);
    assert!(e.contains("its number of shards is 3, not 2"), "{e}");
    let e = merge(&[&one, &two, &one]);
    assert!(
        e.contains(&format!("{one} and {one} are both shard 1/2")),
        "{e}"
    );
    let e = merge(&[&two]);
    assert!(
        e.contains(&format!("shard 1 of 2 missing (given: 2/2 in {two})")),
        "{e}"
    );
    let text = std::fs::read_to_string(&one).unwrap();
    let cut = dir.join("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let cut = cut.to_str().unwrap();
    let e = merge(&[cut, &two]);
    assert!(
        e.contains(&format!(
            "{cut}: not the JSON of `selfother experiment --json`: EOF"
        )),
        "{e}"
    );
    let e = merge(&[&one, "/nonexistent/shard.json"]);
    assert!(e.contains("reading /nonexistent/shard.json"), "{e}");
    // And the two that belong together do merge.
    ok(&["experiment", "merge", &two, &one]);
}

#[test]
fn a_shard_is_k_of_n() {
    for (bad, why) in [
        ("0/3", "shards count from 1"),
        ("4/3", "there are only 3 shards"),
        ("two", "expected K/N"),
        ("1/0", "shards count from 1"),
    ] {
        let e = refused(&["experiment", "--suite", "smoke", "--shard", bad]);
        assert!(
            e.contains("invalid value") && e.contains(why),
            "--shard {bad}: {e}"
        );
    }
    let e = refused(&["experiment", "--suite", "smoke", "merge", "x.json"]);
    assert!(e.contains("cannot be used with"), "{e}");
    let e = refused(&["experiment", "merge"]);
    assert!(e.contains("FILE"), "{e}");
}

/// `scripts/slurm/experiment.sbatch ARGS` with `env`, as Slurm would run it.
fn sbatch_script(args: &[&str], env: &[(&str, &str)], dir: &Path) -> Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm/experiment.sbatch");
    Command::new("bash")
        .arg(script)
        .args(args)
        .envs(env.iter().copied())
        .env("SELFOTHER", env!("CARGO_BIN_EXE_selfother"))
        .current_dir(dir)
        .output()
        .unwrap()
}

/// The script's arguments in every test here: the smoke suite at the short time limit.
fn script_args() -> Vec<&'static str> {
    let mut args = SMOKE[1..].to_vec();
    args.extend(["--max-duration", SHORT_S]);
    args
}

#[test]
fn the_slurm_script_runs_its_array_task_s_shard() {
    let dir = fresh("sbatch-env");
    for k in ["1", "2"] {
        let out = sbatch_script(
            &script_args(),
            &[
                ("SLURM_ARRAY_TASK_ID", k),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
                ("OUT", "shards"),
            ],
            &dir,
        );
        assert!(out.status.success(), "{}", text(&out));
        assert!(
            text(&out).contains(&format!("shard {k}/2 on ")),
            "{}",
            text(&out)
        );
    }
    let files = [
        dir.join("shards/shard-2.json"),
        dir.join("shards/shard-1.json"),
    ];
    assert_merges_to(&files, &dir.join("merged.json"), whole_short());

    let refusal = |args: &[&str], env: &[(&str, &str)], why: &str| {
        let out = sbatch_script(args, env, &dir);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out));
        assert!(text(&out).contains(why), "{why}: {}", text(&out));
    };
    refusal(&script_args(), &[], "not a task of a job array");
    let task3 = [
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ];
    refusal(&script_args(), &task3, "the array must be 1-2");
    let task1 = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ];
    refusal(&["--json", "x.json"], &task1, "--json is the script's");
}

/// A single-node Slurm cluster of the test's own, all its files in `dir`: munged (a key of its
/// own, its own socket), slurmctld and slurmd in the foreground (stopped when dropped).
struct Cluster {
    conf: PathBuf,
    _daemons: Vec<Proc>,
}

impl Cluster {
    /// Why there can be none here, or the cluster, up with its node idle.
    fn start(dir: &Path) -> Result<Cluster, String> {
        // SAFETY: geteuid(2) has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            return Err("Slurm's daemons run as root here, and this is not root".into());
        }
        for tool in [
            "munged",
            "mungekey",
            "slurmctld",
            "slurmd",
            "sbatch",
            "squeue",
        ] {
            if !["/usr/sbin", "/usr/bin"]
                .iter()
                .any(|d| Path::new(d).join(tool).exists())
            {
                return Err(format!(
                    "no {tool}: install Debian's slurmctld slurmd slurm-client munge \
                     (scripts/test.sh does)"
                ));
            }
        }
        let d = |sub: &str| dir.join(sub).to_str().unwrap().to_owned();
        for sub in ["munge", "state", "spool", "log"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(dir.join("munge"), std::fs::Permissions::from_mode(0o700))
            .unwrap();
        let key = d("munge/munge.key");
        let made = Command::new("mungekey")
            .args(["--create", "--keyfile", &key])
            .output()
            .unwrap();
        if !made.status.success() {
            return Err(format!("mungekey: {}", text(&made)));
        }
        let socket = d("munge/munge.socket");
        let munged = Proc::spawn(
            "munged",
            "munged",
            &[
                "--foreground",
                "--force",
                &format!("--key-file={key}"),
                &format!("--socket={socket}"),
                &format!("--log-file={}", d("munge/munged.log")),
                &format!("--pid-file={}", d("munge/munged.pid")),
                &format!("--seed-file={}", d("munge/munged.seed")),
            ],
            &[],
        );
        let deadline = Instant::now() + Duration::from_secs(10);
        while !Path::new(&socket).exists() {
            if Instant::now() > deadline {
                return Err(format!("munged made no socket: {}", munged.text()));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let (ctld_port, slurmd_port) = (support::port(), support::port());
        let conf = dir.join("slurm.conf");
        std::fs::write(
            &conf,
            format!(
                "ClusterName=selfother-test\n\
                 SlurmctldHost=localhost\n\
                 SlurmctldPort={ctld_port}\n\
                 SlurmdPort={slurmd_port}\n\
                 SlurmUser=root\n\
                 SlurmdUser=root\n\
                 AuthType=auth/munge\n\
                 CredType=cred/munge\n\
                 AuthInfo=socket={socket}\n\
                 StateSaveLocation={state}\n\
                 SlurmdSpoolDir={spool}\n\
                 SlurmctldPidFile={log}/slurmctld.pid\n\
                 SlurmdPidFile={log}/slurmd.pid\n\
                 SlurmctldLogFile={log}/slurmctld.log\n\
                 SlurmdLogFile={log}/slurmd.log\n\
                 ProctrackType=proctrack/linuxproc\n\
                 TaskPlugin=task/none\n\
                 SelectType=select/cons_tres\n\
                 SelectTypeParameters=CR_Core\n\
                 JobAcctGatherType=jobacct_gather/none\n\
                 AccountingStorageType=accounting_storage/none\n\
                 JobCompType=jobcomp/none\n\
                 MpiDefault=none\n\
                 ReturnToService=2\n\
                 NodeName=localhost NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
                 PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n",
                state = d("state"),
                spool = d("spool"),
                log = d("log"),
            ),
        )
        .unwrap();
        let conf_arg = conf.to_str().unwrap();
        let ctld = Proc::spawn("slurmctld", "slurmctld", &["-D", "-f", conf_arg], &[]);
        let slurmd = Proc::spawn(
            "slurmd",
            "slurmd",
            &["-D", "-f", conf_arg, "-N", "localhost"],
            &[],
        );
        let cluster = Cluster {
            conf,
            _daemons: vec![slurmd, ctld, munged],
        };
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let state = cluster.client("sinfo", &["--noheader", "--format=%T"]);
            if state.status.success() && String::from_utf8_lossy(&state.stdout).trim() == "idle" {
                return Ok(cluster);
            }
            if Instant::now() > deadline {
                let log = |f| std::fs::read_to_string(dir.join("log").join(f)).unwrap_or_default();
                return Err(format!(
                    "the node is not idle after 30 s: {}\nslurmctld.log:\n{}\nslurmd.log:\n{}",
                    text(&state),
                    log("slurmctld.log"),
                    log("slurmd.log")
                ));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// A Slurm client command (`sbatch`, `squeue`, …) of this cluster.
    fn client(&self, tool: &str, args: &[&str]) -> Output {
        Command::new(tool)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {tool}: {e}"))
    }
}

#[test]
fn a_slurm_job_array_on_a_single_node_cluster() {
    let dir = fresh("slurm");
    let started = Instant::now();
    let cluster = match Cluster::start(&dir.join("cluster")) {
        Ok(c) => c,
        Err(why) => {
            eprintln!("SKIPPED: this test needs a Slurm of its own: {why}");
            return;
        }
    };
    eprintln!("Slurm up in {:.1} s", started.elapsed().as_secs_f64());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm/experiment.sbatch");
    let chdir = format!("--chdir={}", dir.display());
    let mut args = vec![
        "--parsable",
        "--array=1-2",
        "--cpus-per-task=1",
        &chdir,
        script.to_str().unwrap(),
    ];
    let suite = script_args();
    args.extend(&suite);
    let submitted = Command::new("sbatch")
        .args(&args)
        .env("SLURM_CONF", &cluster.conf)
        .env("SELFOTHER", env!("CARGO_BIN_EXE_selfother"))
        .env("OUT", "shards")
        .output()
        .unwrap();
    assert!(submitted.status.success(), "sbatch: {}", text(&submitted));
    let job = String::from_utf8(submitted.stdout)
        .unwrap()
        .trim()
        .to_owned();
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let queue = cluster.client("squeue", &["--noheader", "--jobs", &job]);
        let gone = String::from_utf8_lossy(&queue.stderr).contains("Invalid job id");
        if gone || (queue.status.success() && queue.stdout.iter().all(u8::is_ascii_whitespace)) {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "job {job} still queued after 300 s: {}",
            text(&queue)
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    eprintln!("the array ran in {:.1} s", started.elapsed().as_secs_f64());
    for k in [1, 2] {
        let log = std::fs::read_to_string(dir.join(format!("slurm-{job}_{k}.out")))
            .unwrap_or_else(|e| panic!("task {k}'s output: {e}"));
        assert!(log.contains(&format!("shard {k}/2 of 6 trials")), "{log}");
    }
    let files = [
        dir.join("shards/shard-1.json"),
        dir.join("shards/shard-2.json"),
    ];
    assert_merges_to(&files, &dir.join("merged.json"), whole_short());
    drop(cluster);
    std::fs::remove_dir_all(&dir).unwrap();
}
