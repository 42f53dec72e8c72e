//! A fuzz test of the command line: random argument lists over random files, run in-process through
//! [`nbar::cli::run`], the function the binary calls.
//!
//! Each case writes a mechanism file — a shipped example or a bad-input corpus file, mutated: numbers
//! replaced by extremes (1e308, 5e-324, −0, 2⁶⁴, NaN written as a string…), ids by empty, reserved or
//! colliding ones, bytes deleted, the text cut short — and a times file into a fresh folder, then runs
//! `check`, `simulate`, `render --svg` or `convert` with flags drawn from lists of valid and invalid
//! values and output paths that are fresh, duplicated, the input itself, a symbolic link to it, a
//! folder, in a missing folder, or standard output. Every case must:
//! - return (no panic, no hang: the flags' values keep each run to a few thousand steps);
//! - leave the input as it was (unless `convert --in-place` succeeded);
//! - leave no temporary file behind;
//! - on an error, leave no output at all (outputs are all or nothing), and say something.
//!
//! The normal run draws `CASES` cases from a fixed seed; the long run
//! (`cargo test --release --test cli_fuzz -- --ignored`) draws 10⁶ new ones (docs/ROBUSTNESS.md).
//! PNG output is left out: it needs the GPU adapter for every case, and its limits are tested in
//! `tests/safety.rs`.
#![allow(clippy::unwrap_used)]

use std::fs;
use std::os::fd::AsFd;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

/// Cases of the normal run.
const CASES: u32 = 3000;
/// Cases of the long run, unless `NBAR_FUZZ_CASES` says how many.
const LONG_CASES: u32 = 1_000_000;
/// A case that takes longer than this many seconds is reported.
const SLOW_S: f64 = 1.0;

/// The files mutated into inputs: the shipped examples (first) and the bad-input corpus, and how
/// many of them are examples.
fn seeds() -> (Vec<Vec<u8>>, usize) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    let mut examples = 0;
    for dir in ["assets/examples", "tests/bad-inputs"] {
        let mut paths: Vec<PathBuf> = fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        paths.sort();
        out.extend(paths.iter().map(|p| fs::read(p).unwrap()));
        if examples == 0 {
            examples = out.len();
        }
    }
    (out, examples)
}

/// Values a number in a file is replaced by.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "1e308",
    "-1e308",
    "1e99",
    "1e100",
    "1e-100",
    "1e-101",
    "5e-324",
    "1e-320",
    "18446744073709551616",
    "4294967296",
    "\"NaN\"",
    "\"inf\"",
    "null",
    "true",
    "\"3\"",
    "[]",
    "{}",
    "1e400",
    "-1e-300",
    "360",
    "6.283185307179586",
    "1e15",
    "1.0000000000000002",
];

/// Values a string in a file is replaced by.
const STRINGS: &[&str] = &[
    "\"\"",
    "\"ground\"",
    "\"L3:C\"",
    "\"ground:O4\"",
    "\"O2\"",
    "\"A\"",
    "\"B\"",
    "\"crank\"",
    "\"coupler\"",
    "\"angle\"",
    "\"length\"",
    "\"sketch\"",
    "\"loops\"",
    "\" crank\"",
    "\"~2\"",
    "\"\\u0000\"",
    "\"é\"",
    "1",
    "null",
];

/// How one file is mutated.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the k-th number (mod their count) by `NUMBERS[v]`.
    Number(usize, usize),
    /// Replace the k-th string by `STRINGS[v]`.
    Str(usize, usize),
    /// Delete `len` bytes at a fraction of the text.
    Delete(f64, usize),
    /// Cut the text at a fraction.
    Truncate(f64),
    /// Duplicate the k-th line.
    DuplicateLine(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0..NUMBERS.len()).prop_map(|(k, v)| Mutation::Number(k, v)),
        3 => (any::<usize>(), 0..STRINGS.len()).prop_map(|(k, v)| Mutation::Str(k, v)),
        1 => (0.0..1.0f64, 1..8usize).prop_map(|(f, n)| Mutation::Delete(f, n)),
        1 => (0.0..1.0f64).prop_map(Mutation::Truncate),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
    ]
}

/// A byte range of a file's text.
type Span = (usize, usize);

/// The byte ranges of JSON number tokens and of string tokens in `text` (a rough scan: enough to
/// aim mutations at values).
fn tokens(text: &[u8]) -> (Vec<Span>, Vec<Span>) {
    let (mut numbers, mut strings) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < text.len() {
        let c = text[i];
        if c == b'"' {
            let start = i;
            i += 1;
            while i < text.len() && text[i] != b'"' {
                i += if text[i] == b'\\' { 2 } else { 1 };
            }
            i = (i + 1).min(text.len());
            strings.push((start, i));
        } else if c == b'-' || c.is_ascii_digit() {
            let start = i;
            while i < text.len() && matches!(text[i], b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9') {
                i += 1;
            }
            numbers.push((start, i));
        } else {
            i += 1;
        }
    }
    (numbers, strings)
}

fn mutate(mut text: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        let (numbers, strings) = tokens(&text);
        let splice = |text: &mut Vec<u8>, (a, b): (usize, usize), with: &str| {
            text.splice(a..b, with.bytes());
        };
        match *m {
            Mutation::Number(k, v) if !numbers.is_empty() => {
                splice(&mut text, numbers[k % numbers.len()], NUMBERS[v]);
            }
            Mutation::Str(k, v) if !strings.is_empty() => {
                splice(&mut text, strings[k % strings.len()], STRINGS[v]);
            }
            Mutation::Delete(f, n) => {
                let at = (f * text.len() as f64) as usize;
                let end = (at + n).min(text.len());
                text.drain(at.min(end)..end);
            }
            Mutation::Truncate(f) => text.truncate((f * text.len() as f64) as usize),
            Mutation::DuplicateLine(k) => {
                let lines: Vec<&[u8]> = text.split(|&b| b == b'\n').collect();
                let k = k % lines.len();
                let mut out = Vec::with_capacity(text.len() * 2);
                for (i, line) in lines.iter().enumerate() {
                    out.extend_from_slice(line);
                    out.push(b'\n');
                    if i == k {
                        out.extend_from_slice(line);
                        out.push(b'\n');
                    }
                }
                text = out;
            }
            _ => {}
        }
    }
    text
}

/// An argument, some of them standing for paths made per case.
#[derive(Debug, Clone)]
enum Arg {
    Lit(&'static str),
    /// The input file.
    Input,
    /// A symbolic link to the input.
    Link,
    /// A fresh output file, by number (the same number twice is the same file).
    Out(u8),
    /// A folder.
    Dir,
    /// A file in a folder that does not exist.
    Missing,
    /// The times file.
    Times,
}

fn lit(values: &'static [&'static str]) -> BoxedStrategy<Vec<Arg>> {
    proptest::sample::select(values)
        .prop_map(|v| vec![Arg::Lit(v)])
        .boxed()
}

/// An output path: usually a fresh file, sometimes a troublesome one.
fn output() -> BoxedStrategy<Arg> {
    prop_oneof![
        6 => (0..3u8).prop_map(Arg::Out),
        1 => Just(Arg::Lit("-")),
        1 => Just(Arg::Input),
        1 => Just(Arg::Link),
        1 => Just(Arg::Dir),
        1 => Just(Arg::Missing),
        1 => Just(Arg::Lit("")),
    ]
    .boxed()
}

fn flag_with(name: &'static str, value: BoxedStrategy<Vec<Arg>>) -> BoxedStrategy<Vec<Arg>> {
    value
        .prop_map(move |mut v| {
            v.insert(0, Arg::Lit(name));
            v
        })
        .boxed()
}

fn flag_out(name: &'static str) -> BoxedStrategy<Vec<Arg>> {
    output().prop_map(move |o| vec![Arg::Lit(name), o]).boxed()
}

const STEPS: &[&str] = &[
    "0",
    "1",
    "2",
    "7",
    "100",
    "360",
    "2000",
    "-1",
    "1e3",
    "x",
    "",
    "99999999999999999999999",
];
const REALS: &[&str] = &[
    "0", "1", "-1", "0.01", "1e-300", "5e-324", "1e300", "1e308", "nan", "inf", "-inf", "0.5", "x", "",
    "180", "-82.2", "1e-9", "720",
];
const SWEEPS: &[&str] = &[
    "0:360",
    "-82.2:277",
    "0:180",
    "180:0",
    "5:5",
    "0:1e-12",
    "nan:1",
    "0:inf",
    "-1e99:1e99",
    "1:",
    ":",
    "x:y",
    "0:1e6",
    "0:0.5",
    "-720:720",
    "1e-300:2e-300",
];
const TIMES: &[&str] = &[
    "0,1,2",
    "1,0",
    "0.1",
    "",
    "nan",
    "0,0",
    "1e-300,2e-300",
    "1e6",
    "0.5, 1.5 ,2.5",
    "-1,0,1",
    "1e300",
    "0,inf",
    "3,4,x",
];
const IDS: &[&str] = &[
    "crank", "coupler", "rocker", "ground", "O2", "O4", "A", "B", "C", "L3:C", "", "nope", "rod", "T1",
    "link1", "J1", "x",
];
const SIZES: &[&str] = &[
    "800x600",
    "1x1",
    "0x0",
    "10",
    "axb",
    "100000x100000",
    "8192x8192",
    "-1x5",
    "64x48",
];

fn simulate_flags() -> Vec<BoxedStrategy<Vec<Arg>>> {
    vec![
        flag_with("--steps", lit(STEPS)),
        flag_with("--dt", lit(REALS)),
        flag_with("--sweep", lit(SWEEPS)),
        flag_with("--configuration", lit(&["0", "1", "3", "100", "-1", "x"])),
        flag_with("--ground", lit(IDS)),
        flag_with("--times", lit(TIMES)),
        Just(vec![Arg::Lit("--times-file"), Arg::Times]).boxed(),
        flag_with("--on-limit", lit(&["stop", "reverse", "x"])),
        flag_with("--at-change-point", lit(&["continue", "switch", "x"])),
        flag_out("--csv"),
        flag_out("--json"),
        flag_out("--mcap"),
    ]
}

fn render_flags() -> Vec<BoxedStrategy<Vec<Arg>>> {
    vec![
        flag_out("--svg"),
        flag_out("--svg"),
        flag_with("--size", lit(SIZES)),
        flag_with("--step", lit(STEPS)),
        flag_with("--angle", lit(REALS)),
        flag_with("--contour", lit(&["omega", "alpha", "v", "a", "x"])),
        lit(&[
            "--per-link",
            "--gradient",
            "--all-configurations",
            "--arrows",
            "--acceleration-arrows",
        ]),
        flag_with("--map", lit(&["paper", "turbo", "x"])),
        flag_with("--ground", lit(IDS)),
        (proptest::collection::vec(proptest::sample::select(IDS), 0..3))
            .prop_map(|ids| {
                let mut v = vec![Arg::Lit("--trace")];
                v.extend(ids.into_iter().map(Arg::Lit));
                v
            })
            .boxed(),
        flag_with("--theme", lit(&["light", "dark", "x"])),
    ]
}

fn convert_flags() -> Vec<BoxedStrategy<Vec<Arg>>> {
    vec![
        flag_with("--to", lit(&["sketch", "loop", "x"])),
        flag_with("--to", lit(&["sketch", "loop"])),
        flag_out("-o"),
        lit(&["--in-place"]),
    ]
}

/// A command line: the subcommand, the input (usually), and up to five flags of that command, with
/// now and then a stray token.
fn command() -> impl Strategy<Value = Vec<Arg>> {
    let pick = |name: &'static str, flags: Vec<BoxedStrategy<Vec<Arg>>>| {
        let any_flag = proptest::strategy::Union::new(flags);
        (
            proptest::collection::vec(any_flag, 0..5),
            prop_oneof![8 => Just(Some(Arg::Input)), 1 => Just(Some(Arg::Link)), 1 => Just(None)],
            proptest::option::weighted(
                0.05,
                proptest::sample::select(&["--", "-", "--bogus", "x", "--steps"][..]),
            ),
        )
            .prop_map(move |(flags, input, stray)| {
                let mut args = vec![Arg::Lit("nbar"), Arg::Lit(name)];
                args.extend(input);
                args.extend(flags.into_iter().flatten());
                args.extend(stray.map(Arg::Lit));
                args
            })
            .boxed()
    };
    prop_oneof![
        2 => pick("check", vec![Just(vec![]).boxed()]),
        5 => pick("simulate", simulate_flags()),
        3 => pick("render", render_flags()),
        2 => pick("convert", convert_flags()),
    ]
}

#[derive(Debug, Clone)]
struct Case {
    seed: usize,
    mutations: Vec<Mutation>,
    times: usize,
    args: Vec<Arg>,
}

/// A case: an example three times in four (else a corpus file), unmutated half the time.
fn case(seeds: usize, examples: usize) -> impl Strategy<Value = Case> {
    (
        prop_oneof![3 => 0..examples, 1 => examples..seeds],
        prop_oneof![Just(Vec::new()), proptest::collection::vec(mutation(), 1..3)],
        0..TIMES.len(),
        command(),
    )
        .prop_map(|(seed, mutations, times, args)| Case {
            seed,
            mutations,
            times,
            args,
        })
}

/// Standard output sent to /dev/null while it lives (`check` prints its report there, `-` outputs
/// their data), so a million cases do not flood the test's log.
struct Quiet(std::os::fd::OwnedFd);

impl Quiet {
    fn new() -> Quiet {
        let saved = rustix::io::dup(std::io::stdout().as_fd()).unwrap();
        let null = fs::OpenOptions::new().write(true).open("/dev/null").unwrap();
        rustix::stdio::dup2_stdout(null.as_fd()).unwrap();
        Quiet(saved)
    }
}

impl Drop for Quiet {
    fn drop(&mut self) {
        use std::io::Write;
        // Best effort in a drop: a test whose output stays quiet still reports its result.
        drop(std::io::stdout().flush());
        rustix::stdio::dup2_stdout(self.0.as_fd()).ok();
    }
}

/// Every file under `dir`, recursively.
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if e.file_type().unwrap().is_dir() {
            out.extend(listing(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// How many cases ran, and how many of them succeeded.
static RAN: AtomicUsize = AtomicUsize::new(0);
static SUCCEEDED: AtomicUsize = AtomicUsize::new(0);

fn run_case(root: &Path, seeds: &[Vec<u8>], case: &Case) -> Result<(), TestCaseError> {
    let dir = root.join("case");
    drop(fs::remove_dir_all(&dir));
    fs::create_dir_all(dir.join("folder")).unwrap();
    let input = dir.join("m.json");
    let text = mutate(seeds[case.seed].clone(), &case.mutations);
    fs::write(&input, &text).unwrap();
    std::os::unix::fs::symlink(&input, dir.join("link.json")).unwrap();
    fs::write(dir.join("times.txt"), TIMES[case.times]).unwrap();
    let outs = ["out0.csv", "out1.json", "out2.mcap"];
    let args: Vec<std::ffi::OsString> = case
        .args
        .iter()
        .map(|a| match a {
            Arg::Lit(s) => (*s).into(),
            Arg::Input => input.clone().into(),
            Arg::Link => dir.join("link.json").into(),
            Arg::Out(k) => dir.join(outs[*k as usize]).into(),
            Arg::Dir => dir.join("folder").into(),
            Arg::Missing => dir.join("missing/out.csv").into(),
            Arg::Times => dir.join("times.txt").into(),
        })
        .collect();
    let started = std::time::Instant::now();
    let result = nbar::cli::run(args.clone());
    let took = started.elapsed();
    let ran = RAN.fetch_add(1, Ordering::Relaxed) + 1;
    if ran.is_multiple_of(10_000) {
        eprintln!("cli fuzz: {ran} command lines");
    }
    // A slow case is named, so that the long run shows which inputs cost the most.
    if took.as_secs_f64() > SLOW_S {
        eprintln!(
            "cli fuzz: slow case ({:.1} s): seed file {}, mutations {:?}, args {:?}",
            took.as_secs_f64(),
            case.seed,
            case.mutations,
            &args[1..]
        );
    }
    if result.is_ok() {
        SUCCEEDED.fetch_add(1, Ordering::Relaxed);
    }
    let in_place = case.args.iter().any(|a| matches!(a, Arg::Lit("--in-place")));
    if !(in_place && result.is_ok()) {
        prop_assert_eq!(fs::read(&input).unwrap(), text, "the input changed: {:?}", args);
    }
    let files = listing(&dir);
    let stray: Vec<_> = files
        .iter()
        .filter(|p| p.to_string_lossy().ends_with(".tmp"))
        .collect();
    prop_assert!(stray.is_empty(), "temporaries left: {:?} after {:?}", stray, args);
    if let Err(e) = &result {
        let made: Vec<_> = outs.iter().filter(|o| dir.join(o).exists()).collect();
        prop_assert!(made.is_empty(), "{:?} failed ({e:#}) but wrote {:?}", args, made);
        prop_assert!(!format!("{e}").trim().is_empty(), "{:?}: an empty error", args);
    }
    Ok(())
}

fn fuzz(cases: u32, rng_seed: RngSeed) {
    let started = std::time::Instant::now();
    let (seeds, examples) = seeds();
    let root = std::env::temp_dir().join(format!("nbar-cli-fuzz-{}", std::process::id()));
    fs::create_dir_all(&root).unwrap();
    let mut runner = TestRunner::new(Config {
        cases,
        rng_seed,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    });
    let outcome = {
        let _quiet = Quiet::new();
        runner.run(&case(seeds.len(), examples), |c| run_case(&root, &seeds, &c))
    };
    drop(fs::remove_dir_all(&root));
    if let Err(e) = outcome {
        panic!("{e}");
    }
    // Not a test of nothing: a fair share of the command lines must run through to their outputs.
    let (ran, ok) = (RAN.load(Ordering::Relaxed), SUCCEEDED.load(Ordering::Relaxed));
    eprintln!(
        "{ran} command lines, {ok} succeeded, in {:.0} s",
        started.elapsed().as_secs_f64()
    );
    assert!(ok * 10 >= ran, "only {ok} of {ran} command lines succeeded");
}

#[test]
fn any_command_line_over_any_file_returns_and_loses_nothing() {
    fuzz(CASES, RngSeed::Fixed(0x6e62_6172));
}

#[test]
#[ignore = "long: a million command lines (docs/ROBUSTNESS.md)"]
fn any_command_line_long() {
    let cases = std::env::var("NBAR_FUZZ_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(LONG_CASES);
    fuzz(cases, RngSeed::Random);
}
