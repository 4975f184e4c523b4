//! `omniform optimize`: formation → optimal headings, result file, plot, ROS parameters.

use std::path::PathBuf;

use clap::ValueEnum;

use super::Failure;
use omniform::command::optimize::{
    self, OptimizeRequest, DEFAULT_ROS_NODE, DEFAULT_STARTS, MAX_STARTS,
};
use omniform::optimize::{certify, SolverChoice, DEFAULT_SEED};
use omniform::sim::energy_check::EnergyCheckLevel;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum EnergyCheckMode {
    None,
    Quick,
    Full,
    Dynamic,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(super) enum Solver {
    /// No derivative-free search: the polish's own random floor and kink starts.
    Polish,
    /// Also multi-start Nelder-Mead (argmin).
    NelderMead,
    /// Also a particle swarm (argmin).
    Pso,
    /// Also Nelder-Mead and particle swarm (the paper's pair).
    Both,
}

impl Solver {
    /// The library's choice.
    pub(super) fn choice(self) -> SolverChoice {
        match self {
            Solver::Polish => SolverChoice::Polish,
            Solver::NelderMead => SolverChoice::NelderMead,
            Solver::Pso => SolverChoice::Pso,
            Solver::Both => SolverChoice::Both,
        }
    }
}

/// The help text after the options: examples, outputs, exit status.
const EXAMPLES: &str = include_str!("help/optimize.txt");

/// Optimize the wheel headings of a formation (minimize cond(M) + σmax(M)²).
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation file (JSON, schema v1); `-` reads stdin.
    formation: PathBuf,
    /// Write the result file here instead of stdout.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Also draw the result: FILE.svg, FILE.png, or a PREFIX without extension for both.
    #[arg(long, value_name = "FILE|PREFIX")]
    plot: Option<PathBuf>,
    /// Seed of every random choice (same seed, same result, any thread count).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Number of random starts.
    #[arg(long, default_value_t = DEFAULT_STARTS as u64, value_parser = clap::value_parser!(u64).range(1..=MAX_STARTS as u64))]
    starts: u64,
    /// Derivative-free search(es) before the polish (their end points become further starts).
    #[arg(long, value_enum, default_value_t = Solver::Polish)]
    solver: Solver,
    /// Worker threads (0, the default: every core; formations under 64 modules run on one, where a
    /// pool costs more than it saves; never changes the result).
    #[arg(long, default_value_t = 0, value_parser = super::threads_parser())]
    threads: u64,
    /// Also write the headings as a ROS 2 parameter YAML file.
    #[arg(long)]
    ros_params: Option<PathBuf>,
    /// Node name used in the ROS 2 parameter file.
    #[arg(long, default_value = DEFAULT_ROS_NODE)]
    ros_node: String,
    /// σ-weight W (m²) of f = cond + W·σmax² (1: the paper's f; recorded in the result when ≠ 1).
    #[arg(long, default_value_t = omniform::objective::DEFAULT_SIGMA_WEIGHT)]
    sigma_weight: f64,
    #[command(flatten)]
    certify: super::CertifyArgs,
    /// Energy check of the structure controller recorded in the result (dynamic: on the rapier2d model).
    #[arg(long, value_enum, default_value_t = EnergyCheckMode::Quick)]
    energy_check: EnergyCheckMode,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = OptimizeRequest {
        formation: args.formation,
        seed: args.seed,
        starts: args.starts as usize,
        solver: args.solver.choice(),
        threads: args.threads as usize,
        energy_check: match args.energy_check {
            EnergyCheckMode::None => None,
            EnergyCheckMode::Quick => Some(EnergyCheckLevel::Quick),
            EnergyCheckMode::Full => Some(EnergyCheckLevel::Full),
            EnergyCheckMode::Dynamic => Some(EnergyCheckLevel::Dynamic),
        },
        out: args.out,
        plot: args.plot,
        ros_params: args.ros_params,
        ros_node: args.ros_node,
        sigma_weight: args.sigma_weight,
        certify: args.certify.request(certify::DEFAULT_NODE_LIMIT),
    };
    let report = optimize::run(&req)?;
    super::finish(report.stage(&req), &report.summary(), report.verdict())
}
