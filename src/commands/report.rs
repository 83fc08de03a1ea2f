//! `deltatol report INPUT… --html FILE [--svg DIR]`: the outputs checked
//! before anything runs, the [`Report`](crate::report::html::Report) of the
//! input, the page and its figures written as one set (all, or nothing).

use std::path::{Path, PathBuf};

use crate::cli::ReportArgs;
use crate::commands::report_input as input;
use crate::error::{Error, exit};
use crate::report::html;
use crate::{fsutil, signals};

pub fn run(args: &ReportArgs) -> Result<u8, Error> {
    let kind = input::classify(&args.input)?;
    let html_out =
        fsutil::resolve_output(&args.html).map_err(|e| Error::input(format!("--html {e}")))?;
    if let Some(dir) = &args.svg {
        svg_dir(dir)?;
    }
    let inputs = input::input_files(&kind);
    refuse_clashes(&inputs, &[("--html", &html_out)])?;
    let signals = signals::Stop::install()?;
    let request = input::Request {
        seed: args.seed,
        threads: args.threads.map(usize::from),
        quiet: args.quiet,
        partial: args.partial,
        configs: &args.configs,
        responses: &args.responses,
        allocation: args.allocation,
    };
    let (report, options) = input::load(&kind, &request, signals.flag())?;
    let rendered = html::render(&report, &options);
    // the figures' files, resolved (and checked against the inputs) first
    let mut svg_outs = Vec::new();
    if let Some(dir) = &args.svg {
        for f in &rendered.figures {
            let path = dir.join(format!("{}.svg", f.id));
            let out =
                fsutil::resolve_output(&path).map_err(|e| Error::input(format!("--svg {e}")))?;
            refuse_clashes(&inputs, &[("--html", &html_out), ("--svg", &out)])?;
            svg_outs.push((out, f.svg.as_bytes()));
        }
    }
    let mut files: Vec<(&fsutil::Output, &[u8])> = vec![(&html_out, rendered.html.as_bytes())];
    files.extend(svg_outs.iter().map(|(o, b)| (o, *b)));
    fsutil::write_outputs(&files)?;
    if !args.quiet {
        eprintln!(
            "deltatol: report of {} in {} ({} bytes, {} figures{})",
            report.run.preset,
            args.html.display(),
            rendered.html.len(),
            rendered.figures.len(),
            args.svg
                .as_ref()
                .map_or(String::new(), |d| format!(", each also in {}", d.display()))
        );
    }
    if let Some(code) = signals.exit_code() {
        eprintln!("deltatol: stopped by a signal; the report is marked cancelled");
        return Ok(code);
    }
    Ok(exit::OK)
}

/// Refuses outputs that name an input file or each other.
fn refuse_clashes(inputs: &[PathBuf], outputs: &[(&str, &fsutil::Output)]) -> Result<(), Error> {
    if inputs.is_empty() {
        return fsutil::refuse_clashes(None, outputs);
    }
    for file in inputs {
        fsutil::refuse_clashes(Some(file), outputs)?;
    }
    Ok(())
}

/// `--svg DIR` must be a directory that exists (it is not created).
fn svg_dir(dir: &Path) -> Result<PathBuf, Error> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(dir.to_path_buf()),
        Ok(_) => Err(Error::input(format!(
            "--svg {}: is not a directory",
            dir.display()
        ))),
        Err(_) => Err(Error::input(format!(
            "--svg {}: directory does not exist (create it first)",
            dir.display()
        ))),
    }
}
