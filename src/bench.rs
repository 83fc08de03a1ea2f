//! `deltatol bench`: a fixed workload anyone can run. The embedded `thesis`
//! preset (2^6 configurations) scaled to the requested number of samples,
//! run with one thread and with all threads, full statistics (every
//! response, histograms, the analysis after each round). Also times the
//! first snapshot of the unscaled preset and one analysis of a 2^12 design,
//! a run of the `calibrated` preset against one of `thesis`, the
//! `thesis` and `calibrated` studies on six rods against them, and the
//! Sobol indices of `chains` and of `calibrated` against a run of each
//! (time per model evaluation against time per sample).
//! With `--scaling`, the per-sample time at three sizes a decade apart,
//! measured interleaved so that all three see the same machine.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::analysis::{AnalysisOptions, FactorialData, analyze};
use crate::error::Error;
use crate::mc::{Engine, EngineError};
use crate::preset;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Peak resident memory of this process so far, MiB (Linux; `None` elsewhere).
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn engine_error(e: EngineError) -> Error {
    Error::internal(e.to_string())
}

/// One engine per thread count measured, kept for every run (as the
/// explorer keeps its engine).
fn engines(threads: &[usize]) -> Result<Vec<Engine>, Error> {
    threads
        .iter()
        .map(|&t| Engine::new(Some(t)).map_err(engine_error))
        .collect()
}

/// Time to the first published snapshot of `study` on `engine`.
fn first_snapshot(engine: &Engine, study: &crate::study::Study) -> Result<Duration, Error> {
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let mut first = None;
    engine
        .run(study, &cancel, &mut |_| {
            if first.is_none() {
                first = Some(start.elapsed());
                cancel.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        })
        .map_err(engine_error)?;
    first.ok_or_else(|| Error::internal("no snapshot was published"))
}

/// Why the benchmark stopped before its end.
enum Stop {
    /// Standard output was closed (`deltatol bench | head -2`): not an error.
    Closed,
    Failed(Error),
}

impl From<Error> for Stop {
    fn from(e: Error) -> Self {
        Stop::Failed(e)
    }
}

/// Writes one line to standard output (as it is measured, not at the end).
fn line(text: std::fmt::Arguments<'_>) -> Result<(), Stop> {
    if crate::fsutil::write_stdout(&format!("{text}\n"))? {
        Ok(())
    } else {
        Err(Stop::Closed)
    }
}

pub fn run(samples: u64, repeat: u32, scaling: bool) -> Result<(), Error> {
    let outcome = if scaling {
        measure_scaling(samples, repeat)
    } else {
        measure(samples, repeat)
    };
    match outcome {
        Ok(()) | Err(Stop::Closed) => Ok(()),
        Err(Stop::Failed(e)) => Err(e),
    }
}

/// The `thesis` preset scaled to about `samples` samples (1000 trials per
/// position, at least one position).
fn scaled(base: &crate::study::Study, samples: u64) -> crate::study::Study {
    let configs = base.configurations() as u64;
    let trials = 1000u64;
    let positions = (samples / configs / trials).clamp(1, u64::from(u32::MAX));
    let mut study = base.clone();
    study.monte_carlo.positions = positions as u32;
    study.monte_carlo.samples = trials as u32;
    study
}

/// The thread counts measured: 1, and all cores if more than one.
fn thread_counts() -> Vec<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores > 1 { vec![1, cores] } else { vec![1] }
}

/// "1 thread " or "N threads", aligned.
fn threads_label(threads: usize) -> String {
    if threads == 1 {
        "1 thread ".to_string()
    } else {
        format!("{threads} threads")
    }
}

/// Seconds of one complete run of `study` on `engine`.
fn time_run(engine: &Engine, study: &crate::study::Study) -> Result<f64, Stop> {
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let snap = engine
        .run(study, &cancel, &mut |_| {})
        .map_err(engine_error)?;
    let secs = start.elapsed().as_secs_f64();
    if snap.trials_done != study.total_trials() {
        return Err(Error::internal("benchmark run ended early").into());
    }
    Ok(secs)
}

/// `--scaling`: ns per sample at `samples` / 100, / 10 and `samples`, each
/// thread count, `repeat` rounds of all of them interleaved (the smaller
/// sizes run more often per round, so that every size gets about the same
/// time), and each size against the largest.
fn measure_scaling(samples: u64, repeat: u32) -> Result<(), Stop> {
    let base = preset::load("thesis")?;
    let studies: Vec<_> = [samples / 100, samples / 10, samples]
        .iter()
        .map(|&n| scaled(&base, n))
        .collect();
    let threads = thread_counts();
    let engines = engines(&threads)?;
    let sizes: Vec<String> = studies
        .iter()
        .map(|s| s.total_trials().to_string())
        .collect();
    line(format_args!(
        "deltatol bench --scaling: thesis preset at {} samples; {repeat} interleaved rounds, \
         median ns per sample; {} cores available",
        sizes.join(", "),
        threads.last().copied().unwrap_or(1)
    ))?;
    let largest = studies.last().map_or(1, |s| s.total_trials());
    // ns per sample, [thread count][size]
    let mut ns: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); studies.len()]; threads.len()];
    for _ in 0..repeat {
        for (j, study) in studies.iter().enumerate() {
            let runs = (largest / study.total_trials().max(1)).clamp(1, 10);
            for _ in 0..runs {
                for (k, engine) in engines.iter().enumerate() {
                    let secs = time_run(engine, study)?;
                    ns[k][j].push(secs * 1e9 / study.total_trials() as f64);
                }
            }
        }
    }
    for (k, &t) in threads.iter().enumerate() {
        let medians: Vec<f64> = ns[k].iter().map(|v| median(v.clone())).collect();
        let last = medians.last().copied().unwrap_or(f64::NAN);
        let cells: Vec<String> = sizes
            .iter()
            .zip(&medians)
            .map(|(n, m)| format!("{n}: {m:.2} ns ({:+.1} %)", 100.0 * (m / last - 1.0)))
            .collect();
        line(format_args!(
            "  {}: {}",
            threads_label(t),
            cells.join("   ")
        ))?;
    }
    Ok(())
}

/// The `thesis` and `calibrated` presets at their default size (6.4 M
/// samples) or, for fewer `samples`, both scaled down in the same
/// proportions (100 targets per robot, fewer robots; fewer positions).
fn thesis_and_calibrated(samples: u64) -> Result<(crate::study::Study, crate::study::Study), Stop> {
    let (plain, mut calibrated) = (preset::load("thesis")?, preset::load("calibrated")?);
    let size = samples.min(calibrated.total_trials());
    let plain = scaled(&plain, size);
    let per_robot = u64::from(calibrated.monte_carlo.positions).max(1);
    let robots = size / calibrated.configurations() as u64 / per_robot;
    calibrated.monte_carlo.samples = robots.clamp(1, u64::from(u32::MAX)) as u32;
    Ok((plain, calibrated))
}

/// The `calibrated` preset (the thesis design on calibrated robots) against
/// `thesis`, both at their default size (6.4 M samples) or, for fewer
/// `samples`, both scaled down in the same proportions (100 targets per
/// robot, fewer robots; fewer positions), interleaved on each engine: the
/// time of a calibrated run in units of the uncalibrated one's.
fn calibrated_against_uncalibrated(
    engines: &[Engine],
    thread_counts: &[usize],
    samples: u64,
    repeat: u32,
) -> Result<(), Stop> {
    let (plain, calibrated) = thesis_and_calibrated(samples)?;
    let fits = calibrated.configurations() as u64
        * u64::from(calibrated.monte_carlo.samples)
        * u64::from(calibrated.monte_carlo.replicates);
    for (engine, &threads) in engines.iter().zip(thread_counts) {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for _ in 0..repeat.max(1) {
            a.push(time_run(engine, &plain)?);
            b.push(time_run(engine, &calibrated)?);
        }
        let (a, b) = (median(a), median(b));
        line(format_args!(
            "  calibrated vs uncalibrated, `calibrated` ({} samples, {fits} robots fitted) vs `thesis` \
             ({} samples), {}: {:.3} s vs {:.3} s, {:.2}× (median of {})",
            calibrated.total_trials(),
            plain.total_trials(),
            threads_label(threads).trim_end(),
            b,
            a,
            b / a,
            repeat.max(1)
        ))?;
    }
    Ok(())
}

/// `study` on six rods (`model = "six_rod"`, pairs 40 mm apart, exact):
/// the same trials, the pose kernel.
fn on_six_rods(study: &crate::study::Study) -> crate::study::Study {
    let mut s = study.clone();
    s.geometry.model = Some(crate::study::Model::SixRod);
    s.geometry.rod_spacing_mm = Some([40.0; crate::study::CHAINS]);
    s
}

/// The `thesis` study on six rods against itself as parallelogram, and
/// the `calibrated` study on six rods against `thesis` on six rods, the
/// sizes of [`calibrated_against_uncalibrated`], interleaved: the time per
/// sample of the pose kernel in units of the batched one's.
fn six_rod_against_parallelogram(
    engines: &[Engine],
    thread_counts: &[usize],
    samples: u64,
    repeat: u32,
) -> Result<(), Stop> {
    let (plain, calibrated) = thesis_and_calibrated(samples)?;
    let (six, six_calibrated) = (on_six_rods(&plain), on_six_rods(&calibrated));
    let ns = |secs: f64, s: &crate::study::Study| secs * 1e9 / s.total_trials() as f64;
    for (engine, &threads) in engines.iter().zip(thread_counts) {
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..repeat.max(1) {
            a.push(ns(time_run(engine, &plain)?, &plain));
            b.push(ns(time_run(engine, &six)?, &six));
            c.push(ns(time_run(engine, &six_calibrated)?, &six_calibrated));
        }
        let (a, b, c) = (median(a), median(b), median(c));
        line(format_args!(
            "  six_rod vs parallelogram, `thesis` ({} samples), {}: {b:.1} vs {a:.1} ns/sample, {:.2}×; \
             calibrated six_rod (`calibrated`, {} samples) {c:.1} ns/sample, {:.2}× uncalibrated six_rod \
             (median of {})",
            six.total_trials(),
            threads_label(threads).trim_end(),
            b / a,
            six_calibrated.total_trials(),
            c / b,
            repeat.max(1)
        ))?;
    }
    Ok(())
}

/// Samples of a Sobol run of `sobol_against_run` at its preset's full size
/// (6.4 M samples, `chains` and `calibrated` alike): 2^18, whose 25
/// evaluations per sample on `chains` are about a run of `chains`.
const SOBOL_SAMPLES: u64 = 1 << 18;

/// The Sobol samples for a run of `run_trials` of its preset's
/// `full_trials` samples: [`SOBOL_SAMPLES`] in the same proportion, a power of two, at
/// least 2^10.
fn sobol_samples(run_trials: u64, full_trials: u64) -> u64 {
    let share = (SOBOL_SAMPLES as f64 * run_trials as f64 / full_trials.max(1) as f64) as u64;
    share.next_power_of_two().clamp(1 << 10, SOBOL_SAMPLES)
}

/// `deltatol sobol chains` (the all-high configuration, 2^18 samples)
/// against `deltatol run chains` on each engine, interleaved: the time per
/// model evaluation against the time per sample of a run. For fewer
/// `samples` than `chains` has, both are scaled down alike. Then the same
/// of `calibrated` against a run of it, both scaled as in
/// [`calibrated_against_uncalibrated`]: at the default samples per robot
/// (`[sobol] targets_per_robot`), then at the run's targets per robot.
fn sobol_against_run(
    engines: &[Engine],
    thread_counts: &[usize],
    samples: u64,
    repeat: u32,
) -> Result<(), Stop> {
    let full = preset::load("chains")?;
    let study = if samples < full.total_trials() {
        scaled(&full, samples)
    } else {
        full.clone()
    };
    let sobol_n = sobol_samples(study.total_trials(), full.total_trials());
    sobol_lines(engines, thread_counts, "chains", &study, sobol_n, repeat)?;
    let full = preset::load("calibrated")?;
    let (_, mut study) = thesis_and_calibrated(samples)?;
    let sobol_n = sobol_samples(study.total_trials(), full.total_trials());
    sobol_lines(
        engines,
        thread_counts,
        "calibrated",
        &study,
        sobol_n,
        repeat,
    )?;
    // one fit per run's targets of a robot, as the run has
    let targets = study.monte_carlo.positions;
    study
        .sobol
        .get_or_insert_with(Default::default)
        .targets_per_robot = Some(targets);
    sobol_lines(
        engines,
        thread_counts,
        "calibrated",
        &study,
        sobol_n,
        repeat,
    )
}

/// The Sobol indices of `study` (preset `name`, all-high, `sobol_n`
/// samples) against a run of it on each engine, interleaved, `repeat`
/// times: one line per engine.
fn sobol_lines(
    engines: &[Engine],
    thread_counts: &[usize],
    name: &str,
    study: &crate::study::Study,
    sobol_n: u64,
    repeat: u32,
) -> Result<(), Stop> {
    let responses: Vec<_> = study
        .responses()
        .into_iter()
        .filter(|r| *r != crate::study::Response::Ed)
        .collect();
    let (config, _) = crate::study::sobol::default_config(study);
    let spec = crate::mc::sobol::SobolSpec::new(config, responses, sobol_n, None);
    let cancel = AtomicBool::new(false);
    for (engine, &threads) in engines.iter().zip(thread_counts) {
        let (mut run, mut sobol, mut evaluations, mut cluster) =
            (Vec::new(), Vec::new(), 0, String::new());
        for _ in 0..repeat.max(1) {
            run.push(time_run(engine, study)? * 1e9 / study.total_trials() as f64);
            let start = Instant::now();
            let s = engine
                .sobol(study, &spec, &cancel, &mut |_| {})
                .map_err(|e| Error::internal(e.to_string()))?;
            sobol.push(start.elapsed().as_secs_f64() * 1e9 / s.evaluations.max(1) as f64);
            evaluations = s.evaluations;
            if s.setup.calibrated {
                cluster = format!(", clusters of {}", s.setup.cluster);
            }
        }
        let (run, sobol) = (median(run), median(sobol));
        line(format_args!(
            "  Sobol of `{name}` (all-high, {sobol_n} samples, {evaluations} evaluations{cluster}) vs a run of \
             `{name}` ({} samples), {}: {sobol:.2} ns per evaluation vs {run:.2} ns per sample, {:.2}× (median of {})",
            study.total_trials(),
            threads_label(threads).trim_end(),
            sobol / run,
            repeat.max(1)
        ))?;
    }
    Ok(())
}

fn measure(samples: u64, repeat: u32) -> Result<(), Stop> {
    let base = preset::load("thesis")?;
    let configs = base.configurations() as u64;
    let study = scaled(&base, samples);
    let positions = study.monte_carlo.positions;
    let trials = study.monte_carlo.samples;
    let total = study.total_trials();
    let thread_counts = thread_counts();
    let engines = engines(&thread_counts)?;
    let cores = thread_counts.last().copied().unwrap_or(1);
    line(format_args!(
        "deltatol bench: thesis preset, {configs} configurations × {positions} positions × {trials} samples = {total} samples per run; \
         median of {repeat} interleaved runs per thread count; {cores} cores available"
    ))?;
    // Interleaved (1, all, 1, all, …) so both thread counts see the same
    // machine: on a shared host, speed drifts over minutes.
    let mut secs: Vec<Vec<f64>> = vec![Vec::new(); thread_counts.len()];
    for _ in 0..repeat {
        for k in 0..engines.len() {
            secs[k].push(time_run(&engines[k], &study)?);
        }
    }
    let mut rates = Vec::new();
    for (k, &threads) in thread_counts.iter().enumerate() {
        let s = median(secs[k].clone());
        let rate = total as f64 / s;
        rates.push(rate);
        line(format_args!(
            "  {}: {:>8.1} M samples/s  {:>6.2} ns/sample  ({:.3} s per run)",
            threads_label(threads),
            rate / 1e6,
            1e9 / rate,
            s
        ))?;
    }
    if rates.len() == 2 {
        line(format_args!(
            "  speed-up with {} threads: {:.2}×",
            thread_counts[1],
            rates[1] / rates[0]
        ))?;
    }
    calibrated_against_uncalibrated(&engines, &thread_counts, samples, repeat)?;
    six_rod_against_parallelogram(&engines, &thread_counts, samples, repeat)?;
    sobol_against_run(&engines, &thread_counts, samples, repeat)?;
    let all = engines.last().ok_or_else(|| Error::internal("no engine"))?;
    let firsts: Vec<f64> = (0..repeat.max(5))
        .map(|_| first_snapshot(all, &base).map(|d| d.as_secs_f64() * 1e3))
        .collect::<Result<_, _>>()?;
    line(format_args!(
        "  first complete snapshot of `thesis` (100 × 1000): {:.2} ms (median)",
        median(firsts)
    ))?;
    // one analysis of an unreplicated 2^12 design
    let k = 12;
    let data = FactorialData {
        factors: (0..k).map(|j| format!("f{j}")).collect(),
        y: (0..1usize << k)
            .map(|c| vec![10.0 + (c.count_ones() as f64) + ((c * 7919) % 13) as f64 * 0.01])
            .collect(),
        blocked: false,
    };
    let options = AnalysisOptions {
        pool_order: 3,
        alpha: 0.05,
    };
    let mut times = Vec::new();
    for _ in 0..20 {
        let start = Instant::now();
        analyze(&data, &options).map_err(|e| Error::internal(e.to_string()))?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    line(format_args!(
        "  one analysis of a 2^12 design (4095 effects, ANOVA): {:.2} ms (median of 20)",
        median(times)
    ))?;
    match peak_rss_mib() {
        Some(m) => line(format_args!("  peak resident memory: {m:.1} MiB"))?,
        None => line(format_args!(
            "  peak resident memory: not available on this system"
        ))?,
    }
    Ok(())
}
