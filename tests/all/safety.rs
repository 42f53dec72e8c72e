//! Nothing the user made is lost: an output is never an input or another output, a command's
//! outputs are replaced all together or not at all, and an interrupted or killed run leaves no
//! temporary file behind (or one the next run on that target removes).
#![allow(clippy::unwrap_used)]

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{nbar, text};

/// A fresh folder holding a copy of Jansen's linkage as `m.json`, removed at the end.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let d = std::env::temp_dir().join(format!("nbar-safety-{name}-{}", std::process::id()));
        drop(std::fs::remove_dir_all(&d));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::copy(
            concat!(env!("CARGO_MANIFEST_DIR"), "/assets/examples/jansen.json"),
            d.join("m.json"),
        )
        .unwrap();
        Scratch(d)
    }
    fn path(&self, name: &str) -> String {
        self.0.join(name).to_str().unwrap().to_string()
    }
    /// The names in the folder, sorted.
    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
    /// Temporary files (`.NAME.nbar-PID.tmp`) in the folder.
    fn temporaries(&self) -> Vec<String> {
        self.names()
            .into_iter()
            .filter(|n| n.starts_with('.') && n.ends_with(".tmp"))
            .collect()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        drop(std::fs::remove_dir_all(&self.0));
    }
}

fn jansen() -> Vec<u8> {
    std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/examples/jansen.json"
    ))
    .unwrap()
}

/// Every way of naming the input as an output is refused, by flag and path, and the input is kept.
#[test]
fn an_output_that_is_the_input_is_refused() {
    let s = Scratch::new("input");
    let m = s.path("m.json");
    std::os::unix::fs::symlink(&m, s.path("link.json")).unwrap();
    std::fs::hard_link(&m, s.path("hard.json")).unwrap();
    let dot = format!("{}/./m.json", s.0.display());
    let cases: Vec<Vec<String>> = vec![
        vec!["simulate".into(), m.clone(), "--csv".into(), m.clone()],
        vec!["simulate".into(), m.clone(), "--json".into(), dot.clone()],
        vec!["simulate".into(), m.clone(), "--mcap".into(), s.path("link.json")],
        vec![
            "simulate".into(),
            m.clone(),
            "--steps".into(),
            "3".into(),
            "--csv".into(),
            s.path("hard.json"),
        ],
        vec!["render".into(), m.clone(), "--svg".into(), m.clone()],
        vec![
            "convert".into(),
            m.clone(),
            "--to".into(),
            "loop".into(),
            "-o".into(),
            m.clone(),
        ],
        vec![
            "convert".into(),
            s.path("link.json"),
            "--to".into(),
            "loop".into(),
            "-o".into(),
            s.path("hard.json"),
        ],
    ];
    for args in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = nbar(&args);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("is the input file") && err.contains("never writes over its input"),
            "{args:?}: {err}"
        );
        assert_eq!(std::fs::read(&m).unwrap(), jansen(), "{args:?} changed the input");
    }
    assert!(s.temporaries().is_empty(), "{:?}", s.names());
    // Converting in place is a flag of its own, and atomic.
    let o = nbar(&["convert", &m, "--to", "loop", "--in-place"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let converted = std::fs::read_to_string(&m).unwrap();
    assert!(converted.contains("\"form\": \"loops\""), "{converted}");
    let o = nbar(&["check", &m]);
    assert!(o.status.success(), "{}", text(&o).1);
}

/// Two outputs to one file, an output that is a folder or in a folder that does not exist, two to
/// standard output: refused before anything runs, naming the flags and paths; the files already
/// there are kept as they were.
#[test]
fn outputs_are_checked_before_the_run() {
    let s = Scratch::new("outputs");
    let m = s.path("m.json");
    std::fs::write(s.path("x"), "old x").unwrap();
    std::fs::write(s.path("good.csv"), "old good").unwrap();
    std::fs::create_dir(s.path("somedir")).unwrap();
    let missing = s.path("nodir/a.csv");
    for (args, says) in [
        (
            vec!["--csv", &s.path("x"), "--json", &s.path("x")],
            "are the same file".to_string(),
        ),
        (
            vec!["--csv", &s.path("good.csv"), "--json", &s.path("somedir")],
            format!("--json {}: is a folder", s.path("somedir")),
        ),
        (
            vec!["--csv", &s.path("good.csv"), "--mcap", &missing],
            format!("the folder {} does not exist", s.path("nodir")),
        ),
        (
            vec!["--csv", "-", "--json", "-"],
            "both write to standard output".to_string(),
        ),
    ] {
        let mut all = vec!["simulate", m.as_str()];
        all.extend(args.iter().copied());
        let o = nbar(&all);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{all:?}: {err}");
        assert!(err.contains(&says), "{all:?}: {err}");
        assert!(out.is_empty(), "{all:?}: nothing runs");
    }
    assert_eq!(std::fs::read_to_string(s.path("x")).unwrap(), "old x");
    assert_eq!(std::fs::read_to_string(s.path("good.csv")).unwrap(), "old good");
    let o = nbar(&["render", &m, "--svg", &s.path("x"), "--png", &s.path("x")]);
    assert!(text(&o).1.contains("are the same file"), "{}", text(&o).1);
    assert!(s.temporaries().is_empty(), "{:?}", s.names());
}

/// A target name of 250 characters (the temporary's name is cut to fit, with a hash) is written,
/// and nothing else is left in its folder.
#[test]
fn a_long_target_name_is_written() {
    let s = Scratch::new("long");
    let name = format!("{}.csv", "a".repeat(246));
    let o = short_run(&s, &name);
    assert!(o.status.success(), "{}", text(&o).1);
    assert_eq!(s.names(), vec![name, "m.json".to_string()]);
}

/// A run of 3 steps of the scratch mechanism, its CSV to `target` in the scratch folder.
fn short_run(s: &Scratch, target: &str) -> std::process::Output {
    nbar(&[
        "simulate",
        &s.path("m.json"),
        "--steps",
        "3",
        "--csv",
        &s.path(target),
    ])
}

/// Waits until a temporary file appears in the folder (the run has started writing).
fn wait_for_temporary(s: &Scratch) -> String {
    let start = Instant::now();
    loop {
        if let Some(t) = s.temporaries().into_iter().next() {
            return t;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary appeared: {:?}",
            s.names()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A long run (200 000 steps: tens of seconds, about 0.5 GB by the space estimate) started on
/// `out.csv` (which holds "old").
fn long_run(s: &Scratch) -> std::process::Child {
    std::fs::write(s.path("out.csv"), "old").unwrap();
    Command::new(env!("CARGO_BIN_EXE_nbar"))
        .args([
            "simulate",
            &s.path("m.json"),
            "--steps",
            "200000",
            "--csv",
            &s.path("out.csv"),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// SIGINT or SIGTERM mid-run: the run stops with status 130 and says so, its temporary file is
/// removed, and the old output is untouched.
#[test]
fn an_interrupted_run_leaves_nothing_behind() {
    for signal in ["INT", "TERM"] {
        let s = Scratch::new(&format!("signal-{signal}"));
        let child = long_run(&s);
        let temp = wait_for_temporary(&s);
        assert!(temp.starts_with(".out.csv.nbar-"), "{temp}");
        let status = Command::new("sh")
            .args(["-c", &format!("kill -{signal} {}", child.id())])
            .status()
            .unwrap();
        assert!(status.success());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "{signal}: {}", text(&o).1);
        assert!(text(&o).1.contains("interrupted"), "{}", text(&o).1);
        assert_eq!(std::fs::read_to_string(s.path("out.csv")).unwrap(), "old");
        assert!(s.temporaries().is_empty(), "{signal}: {:?}", s.names());
    }
}

/// SIGKILL cannot be caught: the temporary stays, recognisable by its name, and the next run on the
/// same target removes it.
#[test]
fn a_killed_runs_temporary_is_removed_by_the_next_run() {
    let s = Scratch::new("kill");
    let mut child = long_run(&s);
    let temp = wait_for_temporary(&s);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(Path::new(&s.path(&temp)).exists());
    assert_eq!(std::fs::read_to_string(s.path("out.csv")).unwrap(), "old");
    let o = short_run(&s, "out.csv");
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(s.temporaries().is_empty(), "{:?}", s.names());
    assert!(
        std::fs::read_to_string(s.path("out.csv"))
            .unwrap()
            .starts_with("step,t,")
    );
}

/// A PNG larger than the adapter can read back is refused with the largest size it allows, not a
/// panic, and the SVG asked for in the same command is not written either (all or nothing).
#[test]
fn a_png_too_large_for_the_adapter_is_refused() {
    let s = Scratch::new("png");
    std::fs::write(s.path("o.svg"), "old").unwrap();
    let o = nbar(&[
        "render",
        &s.path("m.json"),
        "--svg",
        &s.path("o.svg"),
        "--png",
        &s.path("o.png"),
        "--size",
        "16384x16384",
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("image size 16384×16384") && err.contains("at most about"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(s.path("o.svg")).unwrap(), "old");
    assert_eq!(s.names(), vec!["m.json".to_string(), "o.svg".to_string()]);
}

/// Reading is bounded: an endless input (`/dev/zero`) is refused after 64 MiB and one byte, quickly,
/// by every command and by `--times-file`.
#[test]
fn an_endless_input_is_refused() {
    for args in [
        vec!["check", "/dev/zero"],
        vec!["simulate", "/dev/zero"],
        vec!["convert", "/dev/zero", "--to", "loop"],
        vec![
            "simulate",
            "assets/examples/jansen.json",
            "--times-file",
            "/dev/zero",
        ],
    ] {
        // Bounded by construction: a reader takes at most 64 MiB + 1 bytes, then refuses.
        let o = nbar(&args);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("cannot read /dev/zero: larger than 64 MiB"),
            "{args:?}: {err}"
        );
    }
}

/// `--mcap -` streams: a recording of 20 000 steps to a pipe holds the process's memory to what a
/// short one takes (within 40 MB), where keeping it whole would take hundreds, and reads back with
/// every message.
#[test]
fn an_mcap_recording_to_standard_output_streams() {
    let peak = |steps: &str| {
        let o = Command::new("sh")
            .args([
                "-c",
                &format!(
                    "/usr/bin/time -f %M {} simulate assets/examples/jansen.json --steps {steps} --mcap - 2>/tmp/nbar-mem-$$ | wc -c; tail -1 /tmp/nbar-mem-$$; rm -f /tmp/nbar-mem-$$",
                    env!("CARGO_BIN_EXE_nbar")
                ),
            ])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        let out = String::from_utf8(o.stdout).unwrap();
        let mut lines = out.lines();
        let bytes: u64 = lines.next().unwrap().trim().parse().unwrap();
        let kb: u64 = lines.next().unwrap_or("0").trim().parse().unwrap_or(0);
        (bytes, kb)
    };
    // scripts/test.sh installs GNU time.
    assert!(
        Path::new("/usr/bin/time").exists(),
        "GNU time (/usr/bin/time) is needed"
    );
    let (short_bytes, short_kb) = peak("100");
    let (long_bytes, long_kb) = peak("20000");
    assert!(
        long_bytes > 100 * short_bytes,
        "{short_bytes} vs {long_bytes} bytes"
    );
    assert!(
        long_kb < short_kb + 40_000,
        "peak memory {short_kb} kB for 100 steps, {long_kb} kB for 20 000"
    );
    let o = nbar(&[
        "simulate",
        "assets/examples/jansen.json",
        "--steps",
        "300",
        "--mcap",
        "-",
    ]);
    let messages = mcap::MessageStream::new(&o.stdout).unwrap().count();
    assert_eq!(messages, 2 * 301);
}

/// A run whose outputs cannot fit the free space where they go is refused before it writes, with
/// both figures (10¹² steps of Jansen's linkage: petabytes).
#[test]
fn a_run_too_large_for_the_disk_is_refused() {
    let s = Scratch::new("space");
    let o = nbar(&[
        "simulate",
        &s.path("m.json"),
        "--steps",
        "1000000000000",
        "--csv",
        &s.path("big.csv"),
        "--mcap",
        &s.path("big.mcap"),
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        // "… has 55.0 GB free": the unit is whatever the free space is.
        err.contains("the run would write about") && err.contains(" free;"),
        "{err}"
    );
    assert!(err.contains("--csv") && err.contains("--mcap"), "{err}");
    // Refused before the run: not even a temporary file was made.
    assert_eq!(s.names(), vec!["m.json".to_string()]);
}

/// An output that is a device (`/dev/null`) is written in place, never replaced by a file; an
/// output that is a symbolic link is written through it: the file it names gets the run, the link
/// stays a link.
#[cfg(unix)]
#[test]
fn a_device_or_a_link_as_output_is_written_through() {
    use std::os::unix::fs::FileTypeExt;
    let s = Scratch::new("through");
    for args in [
        vec!["simulate", "--steps", "50", "--csv", "/dev/null"],
        vec!["simulate", "--steps", "50", "--mcap", "/dev/null"],
        vec!["render", "--svg", "/dev/null"],
    ] {
        let mut all = args.clone();
        all.insert(1, "assets/examples/fourbar-crank-rocker.json");
        let o = nbar(&all);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let kind = std::fs::symlink_metadata("/dev/null").unwrap().file_type();
        assert!(kind.is_char_device(), "{args:?}: /dev/null is still the device");
    }
    let real = s.path("real.csv");
    std::fs::write(&real, "old").unwrap();
    let link = s.path("link.csv");
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    let o = nbar(&["simulate", &s.path("m.json"), "--steps", "10", "--csv", &link]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(),
        "the link stays"
    );
    let text = std::fs::read_to_string(&real).unwrap();
    assert!(text.starts_with("step,t,") && text.lines().count() == 12);
    assert!(s.temporaries().is_empty(), "{:?}", s.names());
}

/// Regression (a file system of no blocks was told it had 0 kB free): an output under `/proc` or
/// `/sys`, which hold no files, is told it cannot be written there, and nothing is written.
#[cfg(target_os = "linux")]
#[test]
fn an_output_on_a_file_system_of_no_files_says_it_cannot_be_written() {
    for target in ["/proc/nbar-out.csv", "/sys/nbar-out.csv"] {
        let o = nbar(&["simulate", "assets/examples/jansen.json", "--csv", target]);
        let err = text(&o).1;
        assert_eq!(o.status.code(), Some(1), "{target}: {err}");
        assert!(err.contains(&format!("cannot write {target}")), "{target}: {err}");
        assert!(!err.contains("free"), "{target}: {err}");
        assert!(!Path::new(target).exists());
    }
}
