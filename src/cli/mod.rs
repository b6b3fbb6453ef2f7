//! The command line: one clap definition, one function per command. It lives in the
//! library so that tests can run any argument list in-process (the fuzz test does).
//! Errors are explained here (anyhow with context) and printed as one line.

mod list;
mod paper;
mod peers;
mod race;
mod reference;
mod run;
mod score;
mod slurm;
mod stability;
mod study;
mod study_args;

use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
#[command(
    name = "sphbench",
    version,
    about = "Verification and benchmarking harness for weakly-compressible SPH",
    arg_required_else_help = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one variant on one problem and write summary.json, CSVs and SVG figures.
    Run(run::RunArgs),
    /// Solve the cavity with the finite-difference reference solver.
    Reference(reference::ReferenceArgs),
    /// List every component, variant key, problem and variant, with citations and ranges.
    List,
    /// The variant matrix and convergence study: runs what the store lacks, writes the report.
    Convergence(study::StudyArgs),
    /// Re-render the convergence report from its store, running nothing.
    Report(study::PlanArgs),
    /// Stability maps: CFL and Fourier limits by bisection, disorder, c/U, h/Δx, Re.
    Stability(stability::StabilityArgs),
    /// Combine the stores of shard output folders and render the report.
    Merge(study::MergeArgs),
    /// The cheapest configuration reaching the peer's cavity accuracy, on 1 and 2 threads
    /// (--quick: two coarse configurations, which do not reach it).
    Race(race::RaceArgs),
    /// Rerun the peers this machine can run (PySPH), then render every stored peer row
    /// into peers.md.
    Peers(peers::PeersArgs),
    /// Score another code's particle field (CSV or .vtu) as our runs are scored.
    Score(score::ScoreArgs),
    /// The paper's three cases: its scheme under every combination of its open choices,
    /// then the departures; writes paper.md with the paper's figures.
    Paper(paper::PaperArgs),
}

/// Where a command writes, with the rule of `output`: created, or replaced when sphbench
/// wrote it, or `--force`.
#[derive(Args, Clone, Debug)]
pub struct OutArgs {
    /// Output folder: created, or replaced whole if sphbench wrote it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing output folder that sphbench did not write.
    #[arg(long)]
    pub force: bool,
}

/// Writes to standard output; a closed pipe ends the program quietly.
pub(crate) struct Stdout;

impl Stdout {
    pub fn line(&self, s: &str) -> anyhow::Result<()> {
        let mut out = std::io::stdout().lock();
        match writeln!(out, "{s}").and_then(|_| out.flush()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Quiet.into()),
            r => r.map_err(|e| anyhow::anyhow!("writing to standard output: {e}")),
        }
    }
}

/// A reader closed standard output: not an error to report.
#[derive(Debug)]
struct Quiet;

impl std::fmt::Display for Quiet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output closed")
    }
}

impl std::error::Error for Quiet {}

/// A line on standard error. A full or closed standard error loses the line; it never
/// stops the program (there is nowhere left to say why).
pub(crate) fn warn(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}").and_then(|_| err.flush());
}

/// `s` as one word for a POSIX shell: bare when it is made of safe characters only, else
/// single-quoted (a `'` inside written as `'\''`).
pub(crate) fn shell_word(s: &str) -> String {
    let safe = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c));
    if safe {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

pub use crate::run::MAX_THREADS;

/// A thread count from the environment variable `var`: 0 (the default, a thread per
/// core) when unset, empty or 0, else an integer in 1..=MAX_THREADS.
fn threads_from_env(var: &str) -> anyhow::Result<usize> {
    match std::env::var(var) {
        Err(std::env::VarError::NotPresent) => Ok(0),
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => match v.trim().parse::<usize>() {
            Ok(n) if n <= MAX_THREADS => Ok(n),
            _ => anyhow::bail!(
                "invalid {var}={v:?} (allowed: 1..={MAX_THREADS}, or 0 or unset for one thread per core)"
            ),
        },
        Err(e) => anyhow::bail!("invalid {var}: {e}"),
    }
}

/// Sets up the global thread pool from RAYON_NUM_THREADS (checked: a value rayon cannot
/// start would make it panic at its first use), or from the cores; checks polars' own
/// POLARS_MAX_THREADS the same way.
fn global_pool() -> anyhow::Result<()> {
    threads_from_env("POLARS_MAX_THREADS")?;
    let threads = threads_from_env("RAYON_NUM_THREADS")?;
    // An embedding program (the tests) may have set the pool up already: that one stands.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    Ok(())
}

/// A progress bar on standard error (hidden when it is not a terminal).
/// On Ctrl-C (SIGINT): say what is kept and how to resume, then exit with 130.
/// Stopping at any moment is safe, because records are renamed into place whole; the runs
/// in flight are lost and rerun by the same command.
pub(crate) fn on_interrupt(store: std::path::PathBuf, command: String) {
    let _ = ctrlc::set_handler(move || {
        let n = std::fs::read_dir(&store)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
            .count();
        warn(&format!(
            "\ninterrupted: {n} finished runs are kept in {}; run `{command}` again to resume from them",
            store.display()
        ));
        std::process::exit(130);
    });
}

/// The machine's cores and a study's concurrent runs (`--jobs`, default: the cores).
pub(crate) fn cores_and_jobs(jobs: Option<usize>) -> anyhow::Result<(usize, usize)> {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let jobs = jobs.unwrap_or(cores);
    anyhow::ensure!(
        (1..=256).contains(&jobs),
        "invalid value for jobs: {jobs} (allowed: 1..=256)"
    );
    Ok((cores, jobs))
}

/// A line per finished piece of work, above the bar on a terminal, on stderr without one
/// (indicatif draws nothing, not even `println`, when stderr is not a terminal).
pub(crate) fn say(pb: &ProgressBar, line: String) {
    if pb.is_hidden() {
        warn(&line);
    } else {
        pb.println(line);
    }
}

/// The bar's line for the k-th of n finished runs of a study: its problem, variant,
/// resolution, status and wall time.
pub(crate) fn run_done(pb: &ProgressBar, k: usize, n: usize, r: &crate::study::store::Record) {
    pb.set_length(n as u64);
    pb.set_position(k as u64);
    let line = format!("{} {} nx={}: {}", r.scene, r.variant, r.nx, r.status);
    pb.set_message(line.clone());
    say(pb, format!("[{k}/{n}] {line} ({:.1} s)", r.wall_seconds));
}

pub(crate) fn progress_bar(label: String) -> ProgressBar {
    let pb = ProgressBar::new(1000);
    pb.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}%  {msg}  ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_prefix(label);
    pb
}

/// The Slurm scripts `convergence ARGS --emit-slurm N` writes for the study folder `out`,
/// with `bin` as the program they run (the scripts' own tests run them with a stub).
pub fn slurm_scripts(
    args: &[&str],
    out: &std::path::Path,
    n: usize,
    bin: &std::path::Path,
) -> anyhow::Result<PathBuf> {
    let cli = Cli::try_parse_from(["sphbench", "convergence"].iter().chain(args))?;
    let Command::Convergence(a) = cli.command else {
        anyhow::bail!("not a convergence command");
    };
    slurm::write_scripts(&a, out, n, bin)
}

/// Runs the command line `args` (program name first); returns the exit code.
pub fn main<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => return clap_error(&e),
    };
    if let Err(e) = global_pool() {
        warn(&format!("error: {e}"));
        return 1;
    }
    let r = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Reference(a) => reference::run(a),
        Command::List => list::run(),
        Command::Convergence(a) => study::convergence(a),
        Command::Report(a) => study::report(a),
        Command::Merge(a) => study::merge(a),
        Command::Stability(a) => stability::run(a),
        Command::Race(a) => race::run(a),
        Command::Paper(a) => paper::run(a),
        Command::Score(a) => score::run(a),
        Command::Peers(a) => peers::run(a),
    };
    match r {
        Ok(()) => 0,
        Err(e) if e.is::<Quiet>() => 0,
        Err(e) => {
            warn(&format!("error: {}", one_line(&e)));
            1
        }
    }
}

/// An error and its causes on one line, joined by ": ", newlines folded. A cause that the
/// line already says (an error whose message quotes its source) is said once.
fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string().replace('\n', " ");
        if !line.contains(&text) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&text);
        }
    }
    line
}

/// Help and version go to standard output (exit 0, or 1 with the reason on standard error
/// if it cannot be written, as on a full device; quietly 0 if its reader closed it); a bare
/// `sphbench` gets the whole help on standard error, exit 2; a usage error is one line on standard
/// error, everything clap says before its usage block, exit 2.
fn clap_error(e: &clap::Error) -> i32 {
    let text = e.render().to_string();
    if !e.use_stderr() {
        return match Stdout.line(text.trim_end()) {
            Ok(()) => 0,
            Err(err) if err.is::<Quiet>() => 0,
            Err(err) => {
                warn(&format!("error: {}", one_line(&err)));
                1
            }
        };
    }
    // No command at all: the whole help, so a first try shows what there is.
    if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        warn(text.trim_end());
        return 2;
    }
    let said: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim_start().starts_with("Usage:"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    warn(&said.join(" "));
    2
}
