//! `ridelab`: run scenarios, analyse, sweep and compare (docs/outputs.md).

use clap::{Parser, Subcommand};
use ridelab_cli::commands;
use ridelab_cli::error::{CliError, CliResult};
use ridelab_cli::output::{OutDir, Replace};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "ridelab", version, about = "Vehicle suspension simulation and controller design", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: timeseries.csv, channels.json, metrics.json, plots, report.html.
    Run {
        scenario: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        /// Override a scenario value by parameter path, e.g. --set vehicle.body.mass=350
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Time-series file format: timeseries.csv, timeseries.parquet or both.
        #[arg(long, value_enum, default_value_t = commands::run::TimeseriesFormat::Csv)]
        format: commands::run::TimeseriesFormat,
    },
    /// Linearise about static equilibrium: state-space matrices and modes.
    Linear {
        scenario: PathBuf,
        /// Print JSON (states, inputs, A, B, modes).
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Frequency response of body acceleration, travel and tyre force to each road input.
    Freq {
        scenario: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        /// Lowest frequency in Hz (a negative value is read as a number and refused).
        #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
        from: f64,
        /// Highest frequency in Hz.
        #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
        to: f64,
        /// Number of log-spaced points.
        #[arg(long, default_value_t = 200)]
        points: usize,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Stationary r.m.s. of a passive linear car on its ISO 8608 road, by the Lyapunov
    /// equation (no simulation): covariance.json.
    Covariance {
        scenario: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        /// Padé order of the wheelbase delay (1 to 12).
        #[arg(long, default_value_t = ridelab::analysis::covariance::DEFAULT_PADE_ORDER)]
        pade_order: usize,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Run several configurations of a scenario and compare their metrics.
    Compare {
        study: PathBuf,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Force loops of a damper model under a sinusoidal stroke at several command levels.
    Characterize {
        damper: PathBuf,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Tune a controller's gains on simulation.
    Tune {
        #[command(subcommand)]
        command: TuneCommand,
    },
    /// Train a controller on simulation.
    Train {
        #[command(subcommand)]
        command: TrainCommand,
    },
    /// Controller design from a scenario's [design] weights.
    Design {
        #[command(subcommand)]
        command: DesignCommand,
    },
    /// Mamdani fuzzy inference systems: evaluate, or write the control surface.
    Fis {
        #[command(subcommand)]
        command: FisCommand,
    },
    /// Takagi–Sugeno models: build the vertex systems, validate them against the nonlinear
    /// model, synthesise a PDC controller by LMIs (docs/takagi-sugeno.md).
    Ts {
        #[command(subcommand)]
        command: TsCommand,
    },
    /// Many runs with parameters drawn from distributions (Monte Carlo), resumable after
    /// an interruption: batch.csv, batch.parquet, batch.json.
    Batch {
        batch: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        /// Worker threads (default: one per core). The results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// A batch with the statistics of every metric: montecarlo.json, statistics.csv,
    /// histograms, empirical CDFs, convergence of the mean, report.html.
    Montecarlo {
        batch: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Minimise a metric expression (CMA-ES, Nelder–Mead) or find a Pareto front
    /// (NSGA-II) over parameter paths, resumable: evaluations.csv/.parquet,
    /// optimization.json, best.toml or pareto.csv, plots, report.html.
    Optimize {
        study: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        #[arg(long)]
        threads: Option<usize>,
    },
    /// FMI 2.0 co-simulation FMUs of a scenario's vehicle or controller (docs/fmi.md).
    Fmu {
        #[command(subcommand)]
        command: FmuCommand,
    },
    /// Vary parameters (in parallel) and tabulate the metrics of every run.
    Sweep {
        sweep: PathBuf,
        #[command(flatten)]
        out: OutArgs,
    },
}

/// Where a command writes, and what it may replace (docs/outputs.md, "Output directories").
#[derive(clap::Args)]
struct OutArgs {
    /// Output directory: created, written complete or not at all, locked while the
    /// command runs. Never `.`, an ancestor of the working directory or a directory that
    /// holds the input file.
    #[arg(long)]
    out: PathBuf,
    /// Replace an existing ridelab output directory (one with a .ridelab-output marker).
    #[arg(long)]
    force: bool,
    /// With --force: also replace a non-empty directory that is not a ridelab output,
    /// deleting everything in it.
    #[arg(long, requires = "force")]
    force_foreign: bool,
}

impl OutArgs {
    /// The output directory of a command that reads `input`.
    fn dir(&self, input: &std::path::Path) -> OutDir {
        OutDir::new(
            &self.out,
            Replace::from_flags(self.force, self.force_foreign),
            &[input],
        )
    }
}

#[derive(Subcommand)]
enum TsCommand {
    /// Vertex systems and premise sectors: ts_model.json.
    Build {
        model: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        /// Override a value of the study file, e.g. --set bounds.margin=0.1
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Nonlinear and T-S models side by side on the test inputs: validation-<case>.csv,
    /// validation.json, plots, report.html.
    Validate {
        model: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// PDC controller by LMIs (needs the `lmi` feature): controller.json, closed_loop.csv,
    /// closed_loop.json, report.html.
    Synthesize {
        model: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        /// e.g. --set synthesis.problem=\"stabilisation\" --set synthesis.decay_rate=0.5
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
}

#[derive(Subcommand)]
enum TuneCommand {
    /// PID gains by Nelder–Mead on simulation; writes pid.json, tuning.csv.
    Pid {
        spec: PathBuf,
        #[command(flatten)]
        out: OutArgs,
    },
}

#[derive(Subcommand)]
enum TrainCommand {
    /// An MLP controller by an evolution strategy; writes weights.json, training.csv.
    Nn {
        spec: PathBuf,
        #[command(flatten)]
        out: OutArgs,
    },
}

#[derive(Subcommand)]
enum FmuCommand {
    /// Write an FMU: modelDescription.xml, the shared library, the scenario as a resource.
    Build {
        scenario: PathBuf,
        /// The FMU file to write (ending in .fmu); written complete or not at all.
        #[arg(long)]
        out: PathBuf,
        /// plant: the vehicle without its controller (road and commands are inputs);
        /// controller: the scenario's controller (its measurements are inputs).
        #[arg(long, value_enum, default_value = "plant")]
        kind: FmuKind,
        /// Replace an existing file.
        #[arg(long)]
        force: bool,
        /// The ridelab-fmu shared library to package (default: beside this binary).
        #[arg(long)]
        library: Option<PathBuf>,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum FmuKind {
    Plant,
    Controller,
}

#[derive(Subcommand)]
enum DesignCommand {
    /// LQR gain u = -K x from [design.lqr]: K, P, Q, R, N, closed-loop eigenvalues.
    Lqr {
        scenario: PathBuf,
        /// Print JSON (docs/outputs.md).
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
}

#[derive(Subcommand)]
enum FisCommand {
    /// Evaluate the FIS at one point; prints {"<output>": value, ...} as JSON.
    Eval {
        fis: PathBuf,
        /// An input value, repeatable: --input deflection=0.01 --input velocity=0.2
        #[arg(long = "input", value_name = "NAME=VALUE")]
        input: Vec<String>,
    },
    /// Write surface.csv (an N x N grid over both input universes) and surface plots.
    Surface {
        fis: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        /// Grid points per input.
        #[arg(long, default_value_t = 21)]
        points: usize,
    },
}

/// Parses `PATH=VALUE`; VALUE is read as a TOML value (a bare word becomes a string):
/// `ridelab::scenario::set`, which the fuzz targets share.
fn parse_sets(sets: &[String]) -> CliResult<Vec<(String, toml::Value)>> {
    ridelab::scenario::set::parse_sets(sets).map_err(CliError::plain)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    ridelab_cli::output::cleanup::install_signal_cleanup();
    let result = match cli.command {
        Command::Run {
            scenario,
            out,
            set,
            format,
        } => parse_sets(&set)
            .and_then(|s| commands::run::cmd(&scenario, &out.dir(&scenario), &s, format)),
        Command::Linear {
            scenario,
            json,
            set,
        } => parse_sets(&set).and_then(|s| commands::linear::cmd(&scenario, json, &s)),
        Command::Freq {
            scenario,
            out,
            from,
            to,
            points,
            set,
        } => parse_sets(&set).and_then(|s| {
            commands::freq::cmd(&scenario, &out.dir(&scenario), from, to, points, &s)
        }),
        Command::Covariance {
            scenario,
            out,
            pade_order,
            set,
        } => parse_sets(&set).and_then(|s| {
            commands::covariance::cmd(&scenario, &out.dir(&scenario), pade_order, &s)
        }),
        Command::Compare { study, out } => commands::compare::cmd(&study, &out.dir(&study)),
        Command::Batch {
            batch,
            out,
            threads,
        } => commands::batch::cmd(
            &batch,
            &out.dir(&batch),
            commands::batch::Kind::Batch,
            threads,
        ),
        Command::Montecarlo {
            batch,
            out,
            threads,
        } => commands::batch::cmd(
            &batch,
            &out.dir(&batch),
            commands::batch::Kind::MonteCarlo,
            threads,
        ),
        Command::Optimize {
            study,
            out,
            threads,
        } => commands::optimize::cmd(&study, &out.dir(&study), threads),
        Command::Sweep { sweep, out } => commands::sweep::cmd(&sweep, &out.dir(&sweep)),
        Command::Fmu {
            command:
                FmuCommand::Build {
                    scenario,
                    out,
                    kind,
                    force,
                    library,
                    set,
                },
        } => parse_sets(&set).and_then(|s| {
            commands::fmu::build(&commands::fmu::BuildArgs {
                scenario: &scenario,
                out: &out,
                kind: match kind {
                    FmuKind::Plant => ridelab::cosim::UnitKind::Plant,
                    FmuKind::Controller => ridelab::cosim::UnitKind::Controller,
                },
                overrides: &s,
                force,
                library: library.as_deref(),
            })
        }),
        Command::Ts { command } => match command {
            TsCommand::Build { model, out, set } => {
                parse_sets(&set).and_then(|s| commands::ts::build(&model, &out.dir(&model), &s))
            }
            TsCommand::Validate { model, out, set } => {
                parse_sets(&set).and_then(|s| commands::ts::validate(&model, &out.dir(&model), &s))
            }
            TsCommand::Synthesize { model, out, set } => parse_sets(&set)
                .and_then(|s| commands::ts::synthesize(&model, &out.dir(&model), &s)),
        },
        Command::Characterize { damper, out } => {
            commands::characterize::cmd(&damper, &out.dir(&damper))
        }
        Command::Tune { command } => match command {
            TuneCommand::Pid { spec, out } => commands::train::pid(&spec, &out.dir(&spec)),
        },
        Command::Train { command } => match command {
            TrainCommand::Nn { spec, out } => commands::train::nn(&spec, &out.dir(&spec)),
        },
        Command::Design { command } => match command {
            DesignCommand::Lqr {
                scenario,
                json,
                set,
            } => parse_sets(&set).and_then(|s| commands::design::lqr(&scenario, json, &s)),
        },
        Command::Fis { command } => match command {
            FisCommand::Eval { fis, input } => commands::fis::eval(&fis, &input),
            FisCommand::Surface { fis, out, points } => {
                commands::fis::surface(&fis, &out.dir(&fis), points)
            }
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
