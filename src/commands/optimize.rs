//! The body of `deltatol optimize PRESET [--json PATH|-] [--write PATH]
//! [--seed S] [--threads T] [--quiet]`: outputs resolved before anything
//! runs, the allocation, its reports and the exit code (0 found, 1 no
//! allocation within the ranges meets the checks, 2 invalid cost model or
//! usage).

use std::io::IsTerminal;
use std::path::Path;

use crate::error::{Error, exit};
use crate::fsutil;
use crate::mc::Engine;
use crate::report::allocation::{AllocationReport, preset_header, text};
use crate::report::json;
use crate::signals;
use crate::study::{Basis, Study};

use crate::optimize::{OptimizeError, Progress, Verdict, allocate};

/// What `deltatol optimize` was asked.
pub struct Request<'a> {
    /// The preset argument (name or path).
    pub source: &'a str,
    /// The study, its seed already overridden by `--seed`.
    pub study: Study,
    pub json: Option<&'a str>,
    pub write: Option<&'a Path>,
    pub threads: Option<usize>,
    pub quiet: bool,
}

/// Runs the command; the exit code.
pub fn run(req: Request) -> Result<u8, Error> {
    let input = Path::new(req.source);
    let input = input.is_file().then_some(input);
    let json_file = req.json.filter(|p| *p != "-").map(Path::new);
    let mut outputs = Vec::new();
    for (flag, path) in [("--json", json_file), ("--write", req.write)] {
        if let Some(path) = path {
            let out =
                fsutil::resolve_output(path).map_err(|e| Error::input(format!("{flag} {e}")))?;
            outputs.push((flag, out));
        }
    }
    let named: Vec<(&str, &fsutil::Output)> = outputs.iter().map(|(f, o)| (*f, o)).collect();
    fsutil::refuse_clashes(input, &named)?;

    let signals = signals::Stop::install()?;
    let engine = Engine::new(req.threads).map_err(|e| Error::internal(e.to_string()))?;
    let show = !req.quiet && std::io::stderr().is_terminal();
    let mut progress = move |p: Progress| {
        if !show {
            return;
        }
        match p {
            Progress::Factorial {
                trials_done,
                trials_total,
            } => eprint!(
                "\rdeltatol optimize: factorial {:>3.0} %   ",
                100.0 * trials_done as f64 / trials_total.max(1) as f64
            ),
            Progress::Verifying { run } => {
                eprint!("\rdeltatol optimize: verification run {run}   ")
            }
        }
    };
    let outcome = allocate(&req.study, &engine, signals.flag(), &mut progress);
    if show {
        eprint!("\r{:60}\r", "");
    }
    let allocation = match outcome {
        Ok(a) => a,
        Err(OptimizeError::Invalid(m)) => {
            return Err(Error::input(format!("{}: {m}", req.source)));
        }
        Err(OptimizeError::Cancelled) => {
            eprintln!("deltatol: optimize stopped by a signal; nothing written");
            return Ok(signals.exit_code().unwrap_or(exit::INTERNAL));
        }
        Err(OptimizeError::Engine(e)) => return Err(Error::internal(e.to_string())),
    };
    let report = AllocationReport::new(&allocation, req.source);
    let json_text = req.json.map(|_| json::to_string(&report));
    let found = allocation.verdict == Verdict::Found;
    let preset_text = found.then(|| {
        crate::preset::to_toml(
            &allocation.allocated,
            &preset_header(&allocation, req.source),
        )
    });
    let mut files: Vec<(&fsutil::Output, &[u8])> = Vec::new();
    for (flag, out) in &outputs {
        let text = if *flag == "--json" {
            json_text.as_deref()
        } else {
            preset_text.as_deref()
        };
        if let Some(text) = text {
            files.push((out, text.as_bytes()));
        }
    }
    fsutil::write_outputs(&files)?;
    if let (Some("-"), Some(t)) = (req.json, &json_text) {
        fsutil::write_stdout(t)?;
    }
    if !req.quiet && req.json != Some("-") {
        fsutil::write_stdout(&text(&allocation, req.source))?;
    }
    if found {
        return Ok(exit::OK);
    }
    for c in allocation.failing() {
        eprintln!(
            "deltatol: no allocation: check {} {} fails even with every factor at its tightest: \
             {} {unit} (value + 2u = {} {unit}) exceeds the limit {} {unit}",
            c.check.response,
            c.check.statistic,
            crate::report::number::sig_u(c.value, c.u),
            crate::report::number::sig(Basis::ValuePlus2u.of(c.value, c.u)),
            crate::report::number::sig(c.check.limit),
            unit = c.check.response.unit()
        );
    }
    if req.write.is_some() {
        eprintln!("deltatol: no allocation, so no preset written");
    }
    Ok(exit::CHECK_FAILED)
}
