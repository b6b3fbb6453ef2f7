//! What a run does with the executor: advance to a steady state, to a fixed end time, or
//! through scored checkpoints; sample the probes into a rolling window; every so often
//! measure the particle distribution (soft failures and the disorder series); say why the
//! run ended.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::error::{Failure, SoftFailure};
use crate::executor::Executor;
pub use crate::monitor::Sample;
use crate::monitor::{Bounds, Monitor};
use crate::problem::{Case, SteadyRule, Termination};

/// Progress report passed to the observer.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub step: u64,
    pub time: f64,
    /// The time the run ends at, at the latest.
    pub t_max: f64,
    pub residual: Option<f64>,
}

/// What watches a run: progress at each window or checkpoint, and the executor after every
/// step (for field output). A closure over `Progress` is an observer that ignores steps.
pub trait Observer {
    fn progress(&mut self, _p: Progress) {}
    /// After each step; `forced` at checkpoints and at the end, where every writer must write.
    fn step(&mut self, _ex: &Executor, _forced: bool) {}
}

impl<F: FnMut(Progress)> Observer for F {
    fn progress(&mut self, p: Progress) {
        self(p)
    }
}

/// How the run ends, as asked.
#[derive(Clone, Debug)]
pub enum Mode {
    /// The case's own termination.
    Case,
    /// A fixed end time (seconds); steady cases are scored over the last window before it,
    /// transient ones at their checkpoints up to it and at it.
    Until(f64),
}

/// The probes over the last window: mean, last snapshot and the spread of the snapshots
/// (standard deviation per probe).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Window {
    pub start: f64,
    pub samples: usize,
    pub mean: Vec<[f64; 2]>,
    pub last: Vec<[f64; 2]>,
    pub spread: Vec<[f64; 2]>,
    /// Standard error of the mean per probe, by batch means (`BATCHES` consecutive batches):
    /// the snapshots are correlated in time, so spread/√n would understate it.
    pub sem: Vec<[f64; 2]>,
}

/// Batches of the batch-means standard error (Flyvbjerg & Petersen 1989): few enough that
/// each batch spans several correlation times of the probe noise, enough for a usable
/// variance.
const BATCHES: usize = 8;

/// The state at a scored time (transient cases): the time and the particles.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub t: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    /// Probe velocities at that instant.
    pub probes: Vec<[f64; 2]>,
}

/// How a run ended and what it recorded.
#[derive(Clone, Debug)]
pub struct Driven {
    /// `None` for a run that reached its end; the failure otherwise.
    pub failure: Option<Failure>,
    /// For steady termination: whether the rule was met (else the cap was reached).
    pub steady: Option<bool>,
    pub residual: Option<f64>,
    /// The change the rule can resolve: max(tolerance, 2 × its noise), units of U.
    pub resolution: Option<f64>,
    /// Every soft failure seen, and those seen after the wall ramp (which count).
    pub flags: Vec<SoftFailure>,
    /// The density-fluctuation bound the run was held to (`monitor::density_bound`).
    pub density_bound: f64,
    pub counted: Vec<SoftFailure>,
    pub window: Option<Window>,
    pub snapshots: Vec<Snapshot>,
    pub series: Vec<Sample>,
}

/// Rolling probe samples over the last `span` seconds.
struct Rolling {
    span: f64,
    buf: VecDeque<(f64, Vec<[f64; 2]>)>,
}

impl Rolling {
    fn push(&mut self, t: f64, v: Vec<[f64; 2]>) {
        self.buf.push_back((t, v));
        while self.buf.front().is_some_and(|(t0, _)| *t0 < t - self.span) {
            self.buf.pop_front();
        }
    }

    /// Mean, spread and SE of the samples of the last `span` seconds.
    fn window(&self, span: f64) -> Option<Window> {
        let t_last = self.buf.back()?.0;
        let from = self.buf.partition_point(|(t, _)| *t < t_last - span);
        let buf: Vec<&[[f64; 2]]> = self.buf.range(from..).map(|(_, v)| &v[..]).collect();
        let (n, first) = (buf.len(), self.buf.get(from)?);
        let m = first.1.len();
        let mut mean = vec![[0.0f64; 2]; m];
        for v in &buf {
            for (a, b) in mean.iter_mut().zip(*v) {
                a[0] += b[0];
                a[1] += b[1];
            }
        }
        for a in &mut mean {
            a[0] /= n as f64;
            a[1] /= n as f64;
        }
        let mut var = vec![[0.0f64; 2]; m];
        for v in &buf {
            for ((s, b), mu) in var.iter_mut().zip(*v).zip(&mean) {
                s[0] += (b[0] - mu[0]).powi(2);
                s[1] += (b[1] - mu[1]).powi(2);
            }
        }
        let spread = var
            .iter()
            .map(|s| [(s[0] / n as f64).sqrt(), (s[1] / n as f64).sqrt()])
            .collect();
        Some(Window {
            start: first.0,
            samples: n,
            sem: batch_sem(&buf, &mean),
            mean,
            last: buf[n - 1].to_vec(),
            spread,
        })
    }
}

/// The probe samples: the line probes at every sample, the dense ones at every
/// [`DENSE_EVERY`]-th.
struct Samples {
    lines: Rolling,
    dense: Rolling,
    taken: usize,
}

impl Samples {
    fn new(span: f64) -> Self {
        let r = || Rolling {
            span,
            buf: VecDeque::new(),
        };
        Samples {
            lines: r(),
            dense: r(),
            taken: 0,
        }
    }

    fn push(&mut self, ex: &Executor, lines: &[[f64; 2]], dense: &[[f64; 2]]) {
        self.lines.push(ex.time, ex.sample(lines));
        if self.taken % DENSE_EVERY == 0 {
            self.dense.push(ex.time, ex.sample(dense));
        }
        self.taken += 1;
    }
}

/// SE of the window mean: the sample deviation of the batch means over √BATCHES.
fn batch_sem(buf: &[&[[f64; 2]]], mean: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let n = buf.len();
    let per = n / BATCHES;
    let mut var = vec![[0.0f64; 2]; mean.len()];
    if per == 0 {
        return var;
    }
    for b in 0..BATCHES {
        let mut bm = vec![[0.0f64; 2]; mean.len()];
        for v in buf.iter().skip(b * per).take(per) {
            for (a, x) in bm.iter_mut().zip(*v) {
                a[0] += x[0] / per as f64;
                a[1] += x[1] / per as f64;
            }
        }
        for ((s, a), mu) in var.iter_mut().zip(&bm).zip(mean) {
            s[0] += (a[0] - mu[0]).powi(2);
            s[1] += (a[1] - mu[1]).powi(2);
        }
    }
    let k = (BATCHES * (BATCHES - 1)) as f64;
    var.iter()
        .map(|s| [(s[0] / k).sqrt(), (s[1] / k).sqrt()])
        .collect()
}

/// Probe samples per window; diagnostics per run and per scored span, at least.
const SAMPLES_PER_WINDOW: f64 = 200.0;
const DIAGNOSTICS_PER_RUN: f64 = 200.0;
const SAMPLES_PER_SPAN: f64 = 50.0;
/// The dense plot lines are sampled at every this many probe samples. They only draw the
/// profiles, and at every sample they cost more than the step itself (258 fitted points
/// against 34 on the cavity: 18 % of a run's time on one thread, measured with perf).
const DENSE_EVERY: usize = 10;

/// The probe points of a run: `points[..lines]` lie on the reference lines (sampled at every
/// probe sample; `scored` marks those in the error norm), the rest draw the dense profiles.
#[derive(Clone, Copy)]
pub struct Probes<'a> {
    pub points: &'a [[f64; 2]],
    pub scored: &'a [bool],
    pub lines: usize,
}

/// Runs `ex` on `case` as `mode` asks. `probes` are sampled into the window; `on_window`
/// reports progress.
pub fn drive(
    ex: &mut Executor,
    case: &Case,
    mode: &Mode,
    probes: Probes,
    observer: &mut dyn Observer,
) -> Driven {
    let (lines, dense_points) = probes.points.split_at(probes.lines);
    let scored = &probes.scored[..probes.lines];
    let (rule, checkpoints, t_end) = plan(case, mode);
    let u0 = case.velocity_scale;
    let r = ex.settings.step;
    let window_len = rule.map(|r| r.window).unwrap_or(t_end / 20.0);
    let fixed_end = matches!(mode, Mode::Until(_));
    let score_len = rule.map_or(window_len, |r| scored_span(&r, fixed_end.then_some(t_end)));
    let bounds = Bounds {
        density: crate::monitor::density_bound(
            (u0 / r.c).powi(2),
            case.corner_pressure,
            case.nu,
            u0,
            case.dx(),
            r.c,
        ),
        energy: case.energy,
        rest_floor: 0.5 * (0.01 * u0).powi(2),
        // A warm start's first window is its start-up transient (the interpolated flow
        // settling on the finer lattice), as the wall ramp is a cold start's.
        grace: match ex.settings.warm {
            true => ex.settings.wall_ramp.max(window_len),
            false => ex.settings.wall_ramp,
        },
    };
    // Enough samples over the scored span for its trends (`drift`), and over the run.
    let every = (t_end / DIAGNOSTICS_PER_RUN).min(score_len / SAMPLES_PER_SPAN);
    let mut monitor = Monitor::new(every, case.dx(), case.rho0, u0, r.c, bounds);
    let mut samples = Samples::new(score_len);
    let sample_every = window_len / SAMPLES_PER_WINDOW;
    let mut next_sample = 0.0;
    let mut out = Driven {
        failure: None,
        steady: None,
        residual: None,
        resolution: None,
        flags: Vec::new(),
        counted: Vec::new(),
        density_bound: bounds.density,
        window: None,
        snapshots: Vec::new(),
        series: Vec::new(),
    };
    // The lists exist after the first rate evaluation; sample the initial state from them.
    ex.compute_rates();
    if let Err(f) = monitor.observe(ex, true) {
        return finish(out, Some(f), monitor, samples, score_len);
    }
    observer.step(ex, true);
    let mut each =
        |ex: &mut Executor, samples: &mut Samples, monitor: &mut Monitor, o: &mut dyn Observer| {
            if ex.time >= next_sample {
                next_sample = ex.time + sample_every;
                samples.push(ex, lines, dense_points);
            }
            monitor.observe(ex, false)?;
            o.step(ex, false);
            Ok(())
        };
    // Scored checkpoints first (transient cases).
    for &t in &checkpoints {
        let r = ex.advance_until(t, &mut |ex| each(ex, &mut samples, &mut monitor, observer));
        observer.progress(Progress {
            step: ex.step,
            time: ex.time,
            t_max: t_end,
            residual: None,
        });
        if let Err(f) = r.and_then(|()| monitor.observe(ex, true)) {
            return finish(out, Some(f), monitor, samples, score_len);
        }
        observer.step(ex, true);
        out.snapshots.push(Snapshot {
            t: ex.time,
            x: ex.fluid.x.clone(),
            y: ex.fluid.y.clone(),
            u: ex.fluid.u.clone(),
            v: ex.fluid.v.clone(),
            probes: ex.sample(probes.points),
        });
    }
    let Some(rule) = rule else {
        // A fixed end after the checkpoints (or none).
        if let Err(f) = ex.advance_until(t_end, &mut |ex| {
            each(ex, &mut samples, &mut monitor, observer)
        }) {
            return finish(out, Some(f), monitor, samples, score_len);
        }
        return finish(out, None, monitor, samples, score_len);
    };
    // Steady windows: the rule is met when the window means change by less than the
    // tolerance, or by less than twice the noise of that change (a drift the sampling cannot
    // resolve). The run then goes on until the scored span, which ends with the window that
    // met the rule, is `rule.score` long.
    let mut stop_at: Option<f64> = None;
    let mut scored_from = 0.0;
    let mut t_next = ex.time + rule.window;
    let mut previous: Option<Window> = None;
    loop {
        // The cap ends the search for a steady state, not the scored span after it.
        let target = t_next.min(stop_at.unwrap_or(rule.t_max));
        if let Err(f) = ex.advance_until(target, &mut |ex| {
            each(ex, &mut samples, &mut monitor, observer)
        }) {
            return finish(out, Some(f), monitor, samples, score_len);
        }
        t_next += rule.window;
        let ended = |t: f64| ex.time >= t * (1.0 - 1e-12);
        if stop_at.is_some_and(ended) {
            return finish(out, None, monitor, samples, score_len);
        }
        if stop_at.is_some() {
            // The scored span ends early once its mean is precise enough.
            let span = ex.time - scored_from;
            let precise = samples
                .lines
                .window(span)
                .is_some_and(|w| sem_rms(&w.sem, scored) <= SCORE_SE * u0);
            if span >= MIN_SCORED_WINDOWS * rule.window * (1.0 - 1e-12) && precise {
                return finish(out, None, monitor, samples, span);
            }
        }
        if let Some(t) = stop_at {
            observer.progress(Progress {
                step: ex.step,
                time: ex.time,
                t_max: t,
                residual: out.residual,
            });
            continue;
        }
        let now = samples.lines.window(rule.window).unwrap_or_default();
        if let Some(prev) = &previous {
            out.residual = Some(change(&now.mean, &prev.mean, scored) / u0);
            let noise = 2.0 * noise(&now.sem, &prev.sem, scored) / u0;
            out.resolution = Some(noise.max(rule.tol));
        }
        previous = Some(now);
        observer.progress(Progress {
            step: ex.step,
            time: ex.time,
            t_max: rule.t_max,
            residual: out.residual,
        });
        let settled = out
            .residual
            .zip(out.resolution)
            .is_some_and(|(r, tol)| r < tol)
            && ex.time >= earliest_verdict(&rule, ex.settings.warm).max(ex.settings.wall_ramp);
        if settled && !fixed_end {
            out.steady = Some(true);
            scored_from = ex.time - rule.window;
            stop_at = Some(ex.time + score_len - rule.window);
            if stop_at.is_some_and(ended) {
                return finish(out, None, monitor, samples, score_len);
            }
        } else if ended(rule.t_max) {
            out.steady = Some(settled);
            return finish(out, None, monitor, samples, score_len);
        }
    }
}

/// The earliest time a steady verdict may come: the rule's, or, for a warm start (already
/// past the spin-up), after [`WARM_WINDOWS`] windows.
fn earliest_verdict(rule: &SteadyRule, warm: bool) -> f64 {
    if warm {
        rule.t_min.min(WARM_WINDOWS * rule.window)
    } else {
        rule.t_min
    }
}

/// Windows a warm start runs before its verdict: the change between two windows must come
/// from the flow at this resolution, not from the interpolation.
const WARM_WINDOWS: f64 = 3.0;

/// The span a steady run is scored over: `rule.score`, or for a fixed end the part of it
/// after `rule.t_min` (the earliest time the flow may be steady), but at least one window.
fn scored_span(rule: &SteadyRule, fixed_end: Option<f64>) -> f64 {
    let s = rule.score.max(rule.window);
    match fixed_end {
        Some(t) => s.min(t - rule.t_min).max(rule.window),
        None => s,
    }
}

/// The steady rule (if any), the checkpoint times and the latest end time of a mode.
fn plan(case: &Case, mode: &Mode) -> (Option<SteadyRule>, Vec<f64>, f64) {
    match (&case.termination, mode) {
        (Termination::Steady(r), Mode::Case) => (Some(*r), vec![], r.t_max),
        (Termination::Steady(r), Mode::Until(t)) => {
            let rule = SteadyRule { t_max: *t, ..*r };
            (Some(rule), vec![], *t)
        }
        (Termination::Checkpoints { times, then }, Mode::Case) => {
            let end = then
                .map(|r| r.t_max)
                .unwrap_or(*times.last().unwrap_or(&0.0));
            (*then, times.clone(), end)
        }
        (Termination::Checkpoints { times, .. }, Mode::Until(t)) => {
            let mut ts: Vec<f64> = times.iter().copied().filter(|&c| c < *t).collect();
            ts.push(*t);
            (None, ts, *t)
        }
    }
}

/// RMS over the scored probes of the change of the window means.
fn change(now: &[[f64; 2]], prev: &[[f64; 2]], scored: &[bool]) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for ((a, b), &k) in now.iter().zip(prev).zip(scored) {
        if k {
            s += (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
            n += 1;
        }
    }
    (s / n.max(1) as f64).sqrt()
}

/// A scored span longer than one window ends as soon as the standard error of its mean,
/// RMS over the scored probes, is below this many U (and it holds at least
/// [`MIN_SCORED_WINDOWS`] windows): the probe noise falls with resolution, and a span
/// that only makes a precise mean more precise costs steps. A fifth of the 0.05 % of U by
/// which a doubled run may move its errors (`study::longtime`); docs/physics.md, "Scored
/// span", gives the measurement that the errors do not move by more than their standard
/// error.
const SCORE_SE: f64 = 1e-4;
const MIN_SCORED_WINDOWS: f64 = 2.0;

/// RMS over the scored probes of the per-probe standard errors (both components).
fn sem_rms(sem: &[[f64; 2]], scored: &[bool]) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (e, &k) in sem.iter().zip(scored) {
        if k {
            s += e[0] * e[0] + e[1] * e[1];
            n += 1;
        }
    }
    (s / n.max(1) as f64).sqrt()
}

/// RMS over the scored probes of the standard error of a change of window means.
fn noise(now: &[[f64; 2]], prev: &[[f64; 2]], scored: &[bool]) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for ((a, b), &k) in now.iter().zip(prev).zip(scored) {
        if k {
            s += a[0] * a[0] + b[0] * b[0] + a[1] * a[1] + b[1] * b[1];
            n += 1;
        }
    }
    (s / n.max(1) as f64).sqrt()
}

/// The driven run, scored over the last `span` seconds of samples: the window of the line
/// probes, with the dense probes' window after them.
fn finish(mut out: Driven, failure: Option<Failure>, m: Monitor, r: Samples, span: f64) -> Driven {
    out.failure = failure;
    out.flags = m.flags;
    out.counted = m.counted;
    out.series = m.series;
    out.window = r.lines.window(span).map(|mut w| {
        if let Some(d) = r.dense.window(span) {
            w.mean.extend(d.mean);
            w.last.extend(d.last);
            w.spread.extend(d.spread);
            w.sem.extend(d.sem);
        }
        w
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scored_span_stays_after_the_earliest_steady_time() {
        let rule = SteadyRule {
            window: 2.0,
            t_min: 23.0,
            tol: 1e-3,
            t_max: 37.0,
            score: 24.0,
        };
        assert_eq!(scored_span(&rule, None), 24.0);
        assert_eq!(scored_span(&rule, Some(92.0)), 24.0);
        assert_eq!(scored_span(&rule, Some(30.0)), 7.0);
        // Before t_min, one window as before.
        assert_eq!(scored_span(&rule, Some(10.0)), 2.0);
        let short = SteadyRule { score: 0.5, ..rule };
        assert_eq!(scored_span(&short, None), 2.0);
    }
}
