//! What the headless commands share (the output flags, the thread limit,
//! the preset with `--seed`, the progress bar), and the commands that live
//! outside `main.rs`: [`map`], [`optimize`], [`report`], [`compare`].

pub mod compare;
pub mod map;
pub mod optimize;
pub mod report;
pub mod report_input;

use std::io::IsTerminal;
use std::path::Path;

use crate::error::Error;
use crate::optimize::cost::FactorCost;
use crate::study::{InvalidStudy, KeyPath, StudyKey};
use crate::{fsutil, preset, study};

/// The input file behind a preset argument, if it names one.
pub fn input_file(source: &str) -> Option<&Path> {
    let path = Path::new(source);
    path.is_file().then_some(path)
}

/// Resolves the output flags before the run, refusing clashes with the input
/// and with each other.
pub fn resolve_outputs<'a>(
    input: Option<&Path>,
    flags: &[(&'a str, Option<&Path>)],
) -> Result<Vec<(&'a str, fsutil::Output)>, Error> {
    let mut outputs = Vec::new();
    for (flag, path) in flags {
        if let Some(path) = path {
            let out =
                fsutil::resolve_output(path).map_err(|e| Error::input(format!("{flag} {e}")))?;
            outputs.push((*flag, out));
        }
    }
    let named: Vec<(&str, &fsutil::Output)> = outputs.iter().map(|(f, o)| (*f, o)).collect();
    fsutil::refuse_clashes(input, &named)?;
    Ok(outputs)
}

/// The worker-thread limit: more threads than this only slow a run down.
pub fn check_threads(threads: Option<usize>) -> Result<(), Error> {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    match threads {
        Some(n) if n > 4 * cores => Err(Error::input(format!(
            "--threads {n}: at most 4 × the {cores} cores of this machine ({})",
            4 * cores
        ))),
        _ => Ok(()),
    }
}

/// The preset, with `--seed` applied.
pub fn load_study(source: &str, seed: Option<u64>) -> Result<study::Study, Error> {
    load_study_with(source, seed, |_| Ok(()))
}

/// [`load_study`] for a command with rules of its own beyond the study's
/// (see [`preset::load_with`]): their errors are located in the preset.
pub fn load_study_with(
    source: &str,
    seed: Option<u64>,
    rules: impl FnOnce(&study::Study) -> Result<(), InvalidStudy>,
) -> Result<study::Study, Error> {
    let mut study = preset::load_with(source, rules)?;
    if let Some(seed) = seed {
        study.monte_carlo.seed = seed;
        study
            .validate()
            .map_err(|e| Error::input(format!("--seed {seed}: {e}")))?;
    }
    Ok(study)
}

/// What `optimize` needs of a study beyond its validation: factors, each
/// with a cost it can search, and checks to meet. (The search refuses the
/// same; here the error is found before anything runs, at its key.)
pub fn optimizable(study: &study::Study) -> Result<(), InvalidStudy> {
    let at = |key: StudyKey| KeyPath::of::<study::Study>(key);
    if study.factors.is_empty() {
        return Err(InvalidStudy::new(
            at(StudyKey::Factors),
            "the study has no factors: there is nothing to allocate",
        ));
    }
    for (i, f) in study.factors.iter().enumerate() {
        FactorCost::of(f, &study.geometry)
            .map_err(|m| InvalidStudy::new(at(StudyKey::Factors).element(i, Some(&f.name)), m))?;
    }
    if study.checks.is_empty() {
        return Err(InvalidStudy::new(
            at(StudyKey::Checks),
            "the study has no [[check]]: without a requirement every tolerance would go to its \
             loosest; add the spec as checks",
        ));
    }
    Ok(())
}

/// A progress bar of `total` samples on stderr, only when stderr is a
/// terminal and not `quiet`.
pub fn progress_bar(total: u64, message: String, quiet: bool) -> Option<indicatif::ProgressBar> {
    (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {percent:>3}% {human_pos}/{human_len} samples, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_message(message);
        bar
    })
}
