//! The command line: one clap definition, one function per command. It lives in the
//! library so that tests can run any argument list in-process (the fuzz test does).
//! Errors are explained here (anyhow with context) and printed as one line.

mod list;
mod race;
mod reference;
mod run;
mod slurm;
mod stability;
mod study;

use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
#[command(
    name = "sphbench",
    version,
    about = "Verification and benchmarking harness for weakly-compressible SPH"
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
    Report(study::StudyArgs),
    /// Stability maps: CFL and Fourier limits by bisection, disorder, c/U, h/Δx, Re.
    Stability(stability::StabilityArgs),
    /// Combine the stores of shard output folders and render the report.
    Merge(study::MergeArgs),
    /// The cheapest configuration reaching the peer's cavity accuracy, on 1 and 2 threads.
    Race(race::RaceArgs),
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
        eprintln!(
            "\ninterrupted: {n} finished runs are kept in {}; run `{command}` again to resume from them",
            store.display()
        );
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
        eprintln!("{line}");
    } else {
        pb.println(line);
    }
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

/// Runs the command line `args` (program name first); returns the exit code.
pub fn main<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            // Help and version go to stdout; usage errors are one line on stderr.
            let text = if e.use_stderr() {
                e.render()
                    .to_string()
                    .lines()
                    .next()
                    .unwrap_or("")
                    .to_string()
            } else {
                e.render().to_string()
            };
            if e.use_stderr() {
                eprintln!("{text}");
            } else {
                let _ = Stdout.line(text.trim_end());
            }
            return code;
        }
    };
    let r = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Reference(a) => reference::run(a),
        Command::List => list::run(),
        Command::Convergence(a) => study::convergence(a),
        Command::Report(a) => study::report(a),
        Command::Merge(a) => study::merge(a),
        Command::Stability(a) => stability::run(a),
        Command::Race(a) => race::run(a),
    };
    match r {
        Ok(()) => 0,
        Err(e) if e.is::<Quiet>() => 0,
        Err(e) => {
            // One line, however deep the chain: causes joined by ": ", newlines folded.
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("error: {msg}");
            1
        }
    }
}
