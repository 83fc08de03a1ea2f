//! Command-line definitions (clap derive). `main.rs` dispatches.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::mc::shard::ShardSpec;
use crate::study::{Response, Statistic};

#[derive(Debug, Parser)]
#[command(
    name = "deltatol",
    version,
    about = "Tolerance analysis of a linear delta robot with an agile-eye wrist: 2^k factorial design, Monte Carlo, effects and ANOVA.",
    long_about = "Tolerance analysis of a linear delta robot with an agile-eye wrist.\n\n\
        Without a command, opens the interactive explorer on the `thesis` preset.\n\
        Exit codes: 0 ok, 1 a check failed, 2 invalid input or usage, 3 internal error."
)]
pub struct Cli {
    /// No colours in the explorer (also when NO_COLOR is set).
    #[arg(long)]
    pub no_color: bool,
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a preset headless: text report, JSON, CSV, pass/fail checks.
    Run {
        /// Embedded preset name (see `deltatol presets`) or path to a .toml file.
        preset: String,
        #[command(flatten)]
        output: Output,
        /// Write per-configuration statistics as CSV to PATH.
        #[arg(long, value_name = "PATH")]
        csv: Option<PathBuf>,
        #[command(flatten)]
        engine: EngineArgs,
        /// Run only shard I of N (0 ≤ I < N) and write its state with
        /// --state; `deltatol merge` folds the states into the run's report.
        #[arg(long, value_name = "I/N", requires = "state", conflicts_with_all = ["json", "csv"])]
        shard: Option<ShardSpec>,
        /// Where the shard's state goes (with --shard).
        #[arg(long, value_name = "PATH", requires = "shard")]
        state: Option<PathBuf>,
    },
    /// The cheapest tolerances that meet every `[[check]]`, verified by Monte
    /// Carlo (the factors' `cost` or `grades`; exit 1 if none within the
    /// ranges meets the checks).
    Optimize {
        /// Embedded preset name or path to a .toml file.
        preset: String,
        #[command(flatten)]
        output: Output,
        /// Write the allocation as a preset without factors (checks kept).
        #[arg(long, value_name = "PATH")]
        write: Option<PathBuf>,
        #[command(flatten)]
        engine: EngineArgs,
    },
    /// Fold the states of `run --shard` into the report of the whole run,
    /// bit-identical to a single `run` (timing fields aside).
    Merge {
        /// State files, in any order.
        #[arg(required = true, value_name = "STATE")]
        states: Vec<PathBuf>,
        #[command(flatten)]
        output: Output,
        /// Write per-configuration statistics as CSV to PATH.
        #[arg(long, value_name = "PATH")]
        csv: Option<PathBuf>,
        /// Merge an incomplete set: the report is marked partial and names
        /// the missing shards.
        #[arg(long)]
        partial: bool,
        /// Also write the merged state (one file for `tui --report` or a
        /// later merge).
        #[arg(long, value_name = "PATH")]
        state: Option<PathBuf>,
    },
    /// Where in the working volume the error is: per cell of the working
    /// cylinder (rings, sectors, layers) for one configuration, as top and
    /// side views, JSON and CSV.
    Map(MapArgs),
    /// Variance-based (Sobol) indices of one configuration: the share of
    /// each response's variance that every part, encoder and the target
    /// position cause, alone (S) and with their interactions (ST), with
    /// their Monte Carlo uncertainty.
    Sobol(SobolArgs),
    /// Is B better than A, and by how much? Paired differences B − A of
    /// every statistic with their Monte Carlo uncertainty: both sides see
    /// the same targets and draws.
    Compare(CompareArgs),
    /// A design report: one self-contained HTML page with the study's
    /// figures (Pareto, half-normal, main-effect and interaction plots,
    /// ANOVA, histograms, the workspace map, calibration, allocation).
    Report(ReportArgs),
    /// Factorial analysis of external data (e.g. measurements of a prototype):
    /// a full 2^k design or a regular 2^(k−p) fraction, found from the rows.
    Analyze {
        /// CSV with a header row: factor columns (−1/+1 or low/high), optional
        /// `replicate` or `block` column, every other column a response.
        csv: PathBuf,
        /// Factor columns, in this order (default: the two-level columns).
        #[arg(long, value_delimiter = ',', value_name = "A,B,…")]
        factors: Option<Vec<String>>,
        #[command(flatten)]
        output: Output,
        /// Unreplicated designs: interactions of this order and up form the error term.
        #[arg(long, default_value_t = 3)]
        pool_order: u32,
        /// Significance level.
        #[arg(long, default_value_t = 0.05)]
        alpha: f64,
    },
    /// List the embedded presets, or print one as TOML to start from.
    Presets {
        /// Preset to print.
        name: Option<String>,
    },
    /// Open the interactive explorer on a preset.
    Tui {
        /// Embedded preset name or path to a .toml file.
        #[arg(default_value = "thesis")]
        preset: String,
        /// No colours (also when NO_COLOR is set).
        #[arg(long)]
        no_color: bool,
        /// Open a finished (merged) run read-only: a state file written by
        /// `deltatol merge --state` or `run --shard`.
        #[arg(long, value_name = "STATE")]
        report: Option<PathBuf>,
    },
    /// Measure throughput on a fixed workload (the thesis preset, scaled).
    Bench {
        /// Samples per measured run (configurations × positions × trials);
        /// the calibrated, six-rod and Sobol comparisons shrink alike below
        /// their presets' 6.4 M samples.
        #[arg(long, default_value_t = 64_000_000)]
        samples: u64,
        /// Runs per thread count; the median is reported.
        #[arg(long, default_value_t = 3)]
        repeat: u32,
        /// Per-sample time at --samples / 100, / 10 and --samples (e.g.
        /// `--scaling --samples 100000000`), interleaved, against the largest.
        #[arg(long)]
        scaling: bool,
    },
}

/// `deltatol compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Side A: an embedded preset name or a .toml file.
    pub a: String,
    /// Side B: another preset, or the same one again with two `--config`.
    pub b: String,
    /// The configurations compared: give it twice, A's label then B's
    /// (default: each preset's all-high configuration, or its only one).
    #[arg(long, value_name = "LABEL")]
    pub config: Vec<String>,
    /// Responses compared (repeat the flag; default: every response both simulate).
    #[arg(long, value_name = "R", value_parser = parse_response)]
    pub response: Vec<Response>,
    /// Statistics compared (repeat the flag; default: mean, std, rms and p95).
    #[arg(long, value_name = "S", value_parser = parse_statistic)]
    pub statistic: Vec<Statistic>,
    /// Compare sides that cannot be paired (other seeds, working volumes or
    /// sizes) as two independent runs.
    #[arg(long)]
    pub unpaired: bool,
    /// Also the difference per cell of the working volume (of the first
    /// --response, default et, and the first --statistic, default the
    /// preset's analysis.statistic), and the cells where |Δ| > 2u.
    #[arg(long)]
    pub map: bool,
    /// With --map: equal-area rings (1 to 64).
    #[arg(long, value_name = "N", default_value_t = 4, requires = "map")]
    pub rings: u32,
    /// With --map: angular sectors, counter-clockwise from +x (1 to 64).
    #[arg(long, value_name = "N", default_value_t = 12, requires = "map")]
    pub sectors: u32,
    /// With --map: layers of equal height (1 to 64).
    #[arg(long, value_name = "N", default_value_t = 4, requires = "map")]
    pub layers: u32,
    #[command(flatten)]
    pub output: Output,
    /// Write one row per difference as CSV to PATH.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Write the comparison as one self-contained HTML page to PATH: the
    /// differences as bars with 2u whiskers, the two histograms overlaid,
    /// and with --map the difference per cell.
    #[arg(long, value_name = "PATH")]
    pub html: Option<PathBuf>,
    /// The seed applies to both sides.
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// `deltatol map`.
#[derive(Debug, Args)]
pub struct MapArgs {
    /// Embedded preset name or path to a .toml file.
    pub preset: String,
    /// The configuration's label (`(1)`, `a`, `abc`, … as `deltatol run`
    /// lists them); default: the worst for the response and statistic, from
    /// a run of the whole design first.
    #[arg(long, value_name = "LABEL")]
    pub config: Option<String>,
    /// The response drawn and whose worst cell is named [default: et].
    #[arg(long, value_name = "R", value_parser = parse_response)]
    pub response: Option<Response>,
    /// The statistic drawn [default: the preset's analysis.statistic].
    #[arg(long, value_name = "S", value_parser = parse_statistic)]
    pub statistic: Option<Statistic>,
    /// Equal-area rings (1 to 64).
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub rings: u32,
    /// Angular sectors, counter-clockwise from +x (1 to 64).
    #[arg(long, value_name = "N", default_value_t = 12)]
    pub sectors: u32,
    /// Layers of equal height (1 to 64).
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub layers: u32,
    /// A calibrated study: map the same robots uncalibrated (default: calibrated).
    #[arg(long)]
    pub uncalibrated: bool,
    #[command(flatten)]
    pub output: Output,
    /// Write one row per cell as CSV to PATH.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// The outputs every reporting command shares (`run`, `optimize`, `merge`,
/// `map`, `analyze`).
#[derive(Debug, Args)]
pub struct Output {
    /// Write the JSON to PATH, or `-` for standard output (instead of the text).
    #[arg(long, value_name = "PATH|-")]
    pub json: Option<String>,
    /// No progress bar and no text (a failed check or a failure's reason
    /// still goes to stderr).
    #[arg(long, short)]
    pub quiet: bool,
}

impl Output {
    /// The JSON file, when `--json` names one (not `-`).
    pub fn json_file(&self) -> Option<&std::path::Path> {
        self.json
            .as_deref()
            .filter(|p| *p != "-")
            .map(std::path::Path::new)
    }
}

/// How the Monte Carlo runs, for every command that runs it (`run`,
/// `optimize`, `map`).
#[derive(Debug, Args)]
pub struct EngineArgs {
    /// Override the preset's random seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = parse_threads)]
    pub threads: Option<u16>,
}

impl EngineArgs {
    pub fn threads(&self) -> Option<usize> {
        self.threads.map(usize::from)
    }
}

/// `deltatol report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A preset (embedded name or .toml path; it is run first), a run's
    /// JSON report (`run --json`), or the state files of a sharded run.
    #[arg(required = true, value_name = "INPUT")]
    pub input: Vec<String>,
    /// Write the HTML page to FILE.
    #[arg(long, value_name = "FILE")]
    pub html: PathBuf,
    /// Also write each figure as its own SVG file into DIR (which must exist).
    #[arg(long, value_name = "DIR")]
    pub svg: Option<PathBuf>,
    /// A configuration whose histograms join the worst and the best (repeatable).
    #[arg(long = "config", value_name = "LABEL")]
    pub configs: Vec<String>,
    /// A response to draw (repeatable; default: every response).
    #[arg(long = "response", value_name = "R", value_parser = parse_response)]
    pub responses: Vec<Response>,
    /// Add `optimize`'s answer (the preset needs costs and checks).
    #[arg(long)]
    pub allocation: bool,
    /// State files: report a merge with shards missing (marked partial).
    #[arg(long)]
    pub partial: bool,
    /// Override the preset's random seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = parse_threads)]
    pub threads: Option<u16>,
    /// No progress bar and no note of what was written.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `deltatol sobol`.
#[derive(Debug, Args)]
pub struct SobolArgs {
    /// Embedded preset name or path to a .toml file.
    pub preset: String,
    /// The configuration's label (`(1)`, `a`, `abc`, … as `deltatol run`
    /// lists them); default: every factor high (or the study's only one).
    #[arg(long, value_name = "LABEL")]
    pub config: Option<String>,
    /// A response to estimate, repeatable [default: every response the study
    /// simulates but `ed`].
    #[arg(long = "response", value_name = "R", value_parser = parse_response)]
    pub responses: Vec<Response>,
    /// Samples N, rows of each of the matrices A and B: N·(k + 2) model
    /// evaluations for k inputs, plus N per group; with --until, the cap.
    #[arg(long, value_name = "N", default_value_t = crate::mc::sobol::DEFAULT_SAMPLES,
          value_parser = parse_sobol_samples)]
    pub samples: u64,
    /// Stop after the first round at which every index's 2u is at most W
    /// (e.g. 0.01); --samples is the cap.
    #[arg(long, value_name = "W", value_parser = parse_width)]
    pub until: Option<f64>,
    #[command(flatten)]
    pub output: Output,
    /// Write one row per response and index as CSV to PATH.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Evaluate only shard I of N (0 ≤ I < N) and write its sums with
    /// --state; `--merge` folds the states into the report of the whole run.
    #[arg(long, value_name = "I/N", requires = "state",
          conflicts_with_all = ["json", "csv", "until", "merge"])]
    pub shard: Option<ShardSpec>,
    /// Where the shard's state goes (with --shard).
    #[arg(long, value_name = "PATH", requires = "shard")]
    pub state: Option<PathBuf>,
    /// The states of every shard of this run (same preset and flags), folded
    /// into its report: the same bits as the run on one machine.
    #[arg(long, value_name = "STATE", num_args = 1.., conflicts_with = "until")]
    pub merge: Vec<PathBuf>,
}

/// A whole number from `min` to `max`, said in words (clap's own range
/// check writes Rust's `1..=65535`).
fn parse_whole(text: &str, min: u64, max: u64) -> Result<u64, String> {
    match text.trim().parse::<u64>() {
        Ok(n) if (min..=max).contains(&n) => Ok(n),
        _ => Err(format!(
            "`{text}` is not a whole number from {min} to {max}"
        )),
    }
}

/// `--threads`: 1 to 65535.
fn parse_threads(text: &str) -> Result<u16, String> {
    let n = parse_whole(text, 1, u64::from(u16::MAX))?;
    u16::try_from(n).map_err(|e| e.to_string())
}

/// `sobol --samples`: 1 to `mc::sobol::MAX_SAMPLES`.
fn parse_sobol_samples(text: &str) -> Result<u64, String> {
    parse_whole(text, 1, crate::mc::sobol::MAX_SAMPLES)
}

/// A width of an index's interval: a number in (0, 1].
fn parse_width(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(w) if w > 0.0 && w <= 1.0 => Ok(w),
        _ => Err(format!("`{text}` is not a number in (0, 1]")),
    }
}

fn parse_response(text: &str) -> Result<Response, String> {
    Response::parse(text).ok_or_else(|| {
        let names: Vec<&str> = Response::ALL.iter().map(|r| r.name()).collect();
        format!("unknown response; one of {}", names.join(", "))
    })
}

fn parse_statistic(text: &str) -> Result<Statistic, String> {
    Statistic::ALL
        .into_iter()
        .find(|s| s.name() == text)
        .ok_or_else(|| {
            let names: Vec<&str> = Statistic::ALL.iter().map(|s| s.name()).collect();
            format!("unknown statistic; one of {}", names.join(", "))
        })
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::*;

    /// `--json`, `--quiet`, `--seed` and `--threads` are each defined once
    /// ([`Output`], [`EngineArgs`]): every command that has one has the
    /// same flag, with the same help.
    #[test]
    fn the_shared_flags_are_one_definition() {
        let cli = Cli::command();
        let help = |command: &str, flag: &str| {
            let sub = cli
                .find_subcommand(command)
                .unwrap_or_else(|| panic!("no {command}"));
            sub.get_arguments()
                .find(|a| a.get_id() == flag)
                .map(|a| a.get_help().map(|h| h.to_string()))
        };
        let reporting = ["run", "optimize", "merge", "map", "analyze"];
        let running = ["run", "optimize", "map"];
        for (flag, commands) in [
            ("json", &reporting[..]),
            ("quiet", &reporting[..]),
            ("seed", &running[..]),
            ("threads", &running[..]),
        ] {
            let first = help(commands[0], flag).flatten();
            assert!(first.is_some(), "{flag}");
            for c in commands {
                assert_eq!(help(c, flag).flatten(), first, "{c} --{flag}");
            }
        }
        assert_eq!(help("merge", "seed"), None, "a merge draws nothing");
        Cli::command().debug_assert();
    }
}
