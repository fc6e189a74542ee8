//! The command line as data: clap definitions of every subcommand and its flags, and
//! the resolution of the shared parameter flags into a validated `Params`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use elevib::excitation::Scenario;
use elevib::params::config;
use elevib::Params;

#[derive(Parser)]
#[command(
    name = "elevib",
    version,
    about = "Longitudinal vibration of high-speed traction elevators: modes, RK4 response and design sweeps",
    long_about = "elevib models a 1:1 roped traction elevator with compensation ropes (Tian et al., Appl. Sci. 2026, 16, 4957) as substructures: traction machine on rubbers, traction sheave, car frame + cabin, counterweight, tension sheave and lumped hoist / compensation ropes. It computes natural frequencies (threshold Jacobi), forced responses (RK4 on a reduced modal model) under sheave eccentricity, braking torque and rail-joint pulses, and sweeps thousands of variants on the CPU or a GPU.\n\nParameters are `section.key` names (see `elevib params`); modes, simulate, params, reproduce and calibrate take --config FILE.toml and repeatable --set key=value, applied in that order over the built-in `paper` preset (a sweep file carries its own base and [set])."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Parameter sources shared by every command.
#[derive(Args, Clone)]
pub struct ParamArgs {
    /// TOML file with parameter overrides (same keys as sections, e.g. [car] load = 0.5).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Override one parameter, e.g. --set car.load=0.5 (repeatable; applied after --config).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

impl ParamArgs {
    pub fn resolve(&self) -> Result<Params, elevib::Error> {
        Ok(config::resolve(self.config.as_deref(), &self.sets)?)
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// Natural frequencies and mode shapes (threshold Jacobi on L^-1 K L^-T).
    Modes(ModesArgs),
    /// One forced-response run: metrics of the cabin acceleration and rope stress.
    Simulate(SimulateArgs),
    /// Run a sweep file: thousands of variants, results in results/<name>/ (open its index.html).
    ///
    /// A sweep file is TOML: `name`; `scenario` or `scenarios`; `[base]` (`preset = "paper"` or
    /// `config = "FILE.toml"`); `[set]` (fixed overrides of any key); `[design]` (`method` =
    /// grid, lhs, sobol, saltelli, morris, fast, finite_diff or ff, with `count`, `seed`, ...);
    /// `[[axis]]` tables (`key`, then `values = [...]`, or `min`, `max`, `steps` and
    /// `spacing = "log"`, or a `dist`); optional `[limits]`, `objective` and `[sensitivity]`.
    /// The README's "Writing a sweep file" has a minimal complete example.
    Sweep(SweepArgs),
    /// Merge the shard folders of one sweep (checks they come from the same file and cover every id once).
    Merge(MergeArgs),
    /// Benchmark: a fixed batch of the paper model (n = 5, eccentric, dt = 1 ms); prints the CPU model, variant-steps/s, the batch split into prepare / integrate / metrics / write, and the preparation per phase.
    Bench(BenchArgs),
    /// Reproduce the paper's studies (sections 2.6 and 4): report.md with tables and SVG plots (in a fresh results/reproduce-N).
    Reproduce(ReproduceArgs),
    /// Fit unknown parameters within bounds to target natural frequencies (least squares on relative error).
    Calibrate(CalibrateArgs),
    /// SVG plots of a sweep's envelopes along its axes (DIR/plots/) and the results page DIR/index.html.
    Plot(PlotArgs),
    /// Sensitivity of a finished sweep by any method (the design's own by default; a grid / lhs / sobol sample gets rbd-fast, delta, pawn and hdmr), regional sensitivity against limits: DIR/sensitivity/sensitivity.md, .json and SVGs.
    Sensitivity(SensitivityArgs),
    /// List every parameter key with its unit, current value and valid range.
    Params(ParamsListArgs),
    /// Filter, sort and pick designs from a sweep's rows: --where, --sort, --top, --pareto; a table with units, csv or json (streamed).
    Query(QueryArgs),
}

#[derive(Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// How many elastic modes to list.
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write M.mtx, K.mtx, C.mtx (Matrix Market) and dofs.csv into DIR.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// First three frequencies for each segment count, e.g. 3,5,10,20 (the paper's Table 1).
    #[arg(long, value_name = "N,N,...", value_delimiter = ',')]
    pub convergence: Option<Vec<u32>>,
}

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// eccentric | braking | rail | combined | travel: switches on exactly that excitation
    /// (combined: all three), whatever the `enabled` flags say.
    #[arg(long)]
    pub scenario: Option<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write a time history CSV (t, cabin_acc, frame_acc, max stress per rope section, inputs;
    /// a trip's columns differ, see the README), and FILE.columns.json beside it with each
    /// column's unit and meaning.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Write the counted rainflow cycles CSV (section, segment, range_mpa, mean_mpa, count,
    /// damage) of every rope segment.
    #[arg(long, value_name = "FILE.csv")]
    pub cycles: Option<PathBuf>,
    /// Run even when the estimated preparation or integration is over its budget (see the README).
    #[arg(long)]
    pub yes: bool,
    /// Travel only: write the trip's time-history plot (SVG) with the constant-speed region
    /// of its ride report marked.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Rerun one variant of a sweep results folder exactly as the sweep ran it (its sweep
    /// file's [base] and [set], its design point and scenario) and compare with its row.
    #[arg(long, value_name = "DIR", requires = "id")]
    pub from: Option<PathBuf>,
    /// With --from: the variant's id (the `id` column of DIR/variants.csv).
    #[arg(long, value_name = "N", requires = "from")]
    pub id: Option<u64>,
}

#[derive(Args)]
pub struct SweepArgs {
    /// The sweep file (TOML), e.g. sweeps/paper.toml.
    pub file: PathBuf,
    /// Results folder (default: results/<name>, or results/<name>/shard-K-of-N).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// auto: a hardware GPU when a probe on the sweep's first variant shows it faster than the CPU, else the CPU; gpu: any adapter (lavapipe too); cpu.
    #[arg(long, default_value = "auto", value_name = "auto|gpu|cpu")]
    pub backend: String,
    /// The CPU kernel's arithmetic: f64, or f32 for screening (twice the lanes per vector: eight per AVX2 vector, sixteen per AVX-512 one; every metric within the GPU path's tolerance table of f64, see docs/model.md).
    #[arg(long, default_value = "f64", value_name = "f64|f32")]
    pub precision: String,
    /// Overwrite an existing results folder.
    #[arg(long)]
    pub force: bool,
    /// Continue an interrupted sweep in the results folder (verifies every finished row; an empty or missing folder simply starts, a complete one is verified).
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Run only the K-th of N deterministic slices (ids with id mod N = K - 1).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Print the variant count and the first few variants, run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Allow more than 1e8 variants and work estimated over the budgets (see the README).
    #[arg(long)]
    pub yes: bool,
    /// Worker threads (default: all cores; at most 4 per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress output on stderr (warnings and errors only).
    #[arg(long)]
    pub quiet: bool,
    /// Do not run the sensitivity analysis at the end of a sensitivity design's sweep (saltelli, morris, fast, finite_diff, ff).
    #[arg(long)]
    pub no_analysis: bool,
    /// Saltelli / fast / finite_diff: double the design (every row kept) and resume until every S1 and ST interval (dgsm for finite_diff) is narrower than W (over the design's until_ci).
    #[arg(long, value_name = "W")]
    pub until_ci: Option<f64>,
    /// With --until-ci: grow to at most N variants (over the design's until_budget).
    #[arg(long, value_name = "N")]
    pub until_budget: Option<u64>,
    /// Integrate every variant, also those identical to another for their scenario (same bytes, more time).
    #[arg(long)]
    pub no_dedupe: bool,
    /// GPU kernel: lanes (a variant per invocation), group (a variant per workgroup), or auto (the faster on a probe of the first batch).
    #[arg(long, default_value = "auto", value_name = "auto|lanes|group")]
    pub kernel: String,
    /// GPU: variants per batch (default: from the adapter's limits and a probe).
    #[arg(long, value_name = "N")]
    pub gpu_batch: Option<usize>,
    /// GPU: batches in flight (default 2; 1: no overlap of host and device work).
    #[arg(long, value_name = "N")]
    pub gpu_depth: Option<usize>,
    /// With --resume: continue rows made by another build of elevib or another backend
    /// class (CPU f64 / CPU f32 / GPU f32) when you know the difference does not change the results;
    /// the manifest records who made which rows and that you accepted it.
    #[arg(long, requires = "resume")]
    pub accept_build: bool,
    /// A limit every design must meet, e.g. --limit "acc_wk_max_pp<=0.25" (repeatable; added to the sweep file's [limits] and the built-in EN 81 rope check).
    #[arg(long = "limit", value_name = "METRIC<=VALUE")]
    pub limits: Vec<String>,
    /// What picks the best passing design: METRIC (minimised), "min METRIC" or "max METRIC" (over the sweep file's objective; default: the first limit's metric).
    #[arg(long, value_name = "[min|max] METRIC")]
    pub objective: Option<String>,
}

#[derive(Args)]
pub struct MergeArgs {
    /// Shard result folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged results.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Overwrite an existing output folder.
    #[arg(long)]
    pub force: bool,
    /// Merge shards made by different builds of elevib or backend classes (the merged
    /// manifest records who made which shard and that you accepted it).
    #[arg(long)]
    pub accept_build: bool,
    /// The sweep file the shards ran (default: the one their manifests name), whose
    /// design every row is checked against.
    #[arg(long, value_name = "FILE.toml")]
    pub sweep: Option<PathBuf>,
    /// A limit every design must meet, as for `elevib sweep` (repeatable; added to the sweep file's [limits] and the built-in EN 81 rope check).
    #[arg(long = "limit", value_name = "METRIC<=VALUE")]
    pub limits: Vec<String>,
    /// What picks the best passing design, as for `elevib sweep` (over the sweep file's objective).
    #[arg(long, value_name = "[min|max] METRIC")]
    pub objective: Option<String>,
}

#[derive(Args)]
pub struct BenchArgs {
    /// cpu, or gpu (prints the GPU figure beside the CPU one).
    #[arg(long, default_value = "cpu", value_name = "cpu|gpu")]
    pub backend: String,
    /// The CPU kernel: auto (the fastest this CPU runs: avx512, else avx2, else portable), or one of them by name (to compare them on one machine).
    #[arg(long, default_value = "auto", value_name = "auto|avx512|avx2|portable")]
    pub cpu_kernel: String,
    /// The CPU kernel's arithmetic: f64, or f32 for screening (twice the lanes per vector: eight per AVX2 vector, sixteen per AVX-512 one; every metric within the GPU path's tolerance table of f64, see docs/model.md).
    #[arg(long, default_value = "f64", value_name = "f64|f32")]
    pub precision: String,
    /// Variants in the batch.
    #[arg(long, default_value_t = 2000)]
    pub variants: usize,
    /// Simulated seconds per variant.
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Timed repetitions (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// n, segments per rope section. Other than 5 the step is the auto step (1 ms is
    /// beyond the RK4 stability limit from about n = 8): shorten --duration for large n.
    #[arg(long, default_value_t = 5, value_name = "N")]
    pub segments: u32,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// GPU kernel for --backend gpu: lanes, group, or auto (the faster on a probe).
    #[arg(long, default_value = "auto", value_name = "auto|lanes|group")]
    pub kernel: String,
    /// With --backend gpu: time the GPU only (no CPU figure; for batches too large to run on the CPU).
    #[arg(long)]
    pub gpu_only: bool,
    /// Time the sensitivity analysis instead (bootstrap of 8 factors x 4096 base points;
    /// the analysis of a synthetic 1.3e6-row folder, ~400 MB in the temp dir, removed after;
    /// each given-data estimator on 1e6 rows x 10 factors x 1000 resamples).
    #[arg(long)]
    pub sensitivity: bool,
}

#[derive(Args)]
pub struct SensitivityArgs {
    /// A finished sweep folder, e.g. results/low-load-sensitivity.
    pub dir: PathBuf,
    /// Methods (repeatable, or a comma list): sobol, morris, fast, rbd-fast, delta, pawn, dgsm, ff, hdmr, rsa (default: the design's own; for a grid, lhs or sobol sample rbd-fast, delta, pawn and hdmr).
    #[arg(long = "method", value_name = "NAME[,NAME]")]
    pub methods: Vec<String>,
    /// Regional sensitivity against a limit, e.g. "acc_wk_max_pp<=0.25" (repeatable; >= too): per factor the KS distance between passing and failing rows and the pass fraction per factor bin.
    #[arg(long = "limit", value_name = "METRIC<=VALUE")]
    pub limits: Vec<String>,
    /// Factors whose total effect is below this (the upper end of its interval) can be fixed (default 0.01); giving it adds the comparison section to a report of one method.
    #[arg(long, value_name = "SHARE")]
    pub fix_below: Option<f64>,
    /// Where the report goes (default DIR/sensitivity/; the report a sweep wrote into DIR is left as it is).
    #[arg(long, value_name = "OUT")]
    pub out: Option<PathBuf>,
    /// A metric to analyse (repeatable; default: the sweep file's [sensitivity] metrics, else all).
    #[arg(long = "metric", value_name = "NAME")]
    pub metrics: Vec<String>,
    /// Only this scenario (default: every scenario of the sweep).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Bootstrap resamples for the confidence intervals (default 1000; 0: none).
    #[arg(long, value_name = "B")]
    pub bootstrap: Option<usize>,
    /// Confidence level of the intervals (default 0.95).
    #[arg(long, value_name = "LEVEL")]
    pub confidence: Option<f64>,
    /// Seed of the bootstrap resampling (default 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The sweep file that ran (default: the one DIR/manifest.json names).
    #[arg(long, value_name = "FILE.toml")]
    pub sweep: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print sensitivity.json to stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct ReproduceArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// Output folder (default: a fresh results/reproduce-N, or results/reproduce-quick-N
    /// with --quick). The committed report: --out results/paper --force.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace a report already in --out.
    #[arg(long)]
    pub force: bool,
    /// Short durations and few variants (seconds; what CI runs); claims that need the
    /// full run are marked "not judged".
    #[arg(long)]
    pub quick: bool,
    /// Also write summary.json with the key figures.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// An unknown and its bounds, KEY=MIN:MAX (repeatable), e.g. hoistway.travel=8:150.
    #[arg(long = "unknown", value_name = "KEY=MIN:MAX", required = true)]
    pub unknowns: Vec<String>,
    /// Target elastic frequencies in Hz, ascending (default: the paper's Table 3 ADAMS column).
    #[arg(long, value_name = "F1,F2,...", value_delimiter = ',')]
    pub target: Option<Vec<f64>>,
    /// Read the targets from a file (numbers separated by commas, spaces or newlines).
    #[arg(long, value_name = "FILE", conflicts_with = "target")]
    pub target_file: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct QueryArgs {
    /// A sweep results folder, e.g. results/paper.
    pub dir: PathBuf,
    /// Keep rows where COLUMN OP VALUE holds, e.g. "safety_factor_min >= 12" or "scenario == rail" (OP: <=, >=, <, >, ==, !=; repeatable, all must hold).
    #[arg(long = "where", value_name = "CONDITION")]
    pub conditions: Vec<String>,
    /// Order by a column: KEY (smallest first) or KEY:desc.
    #[arg(long, value_name = "KEY[:asc|:desc]")]
    pub sort: Option<String>,
    /// Only the first N rows (with --sort: the N best, kept in a bounded heap).
    #[arg(long, value_name = "N")]
    pub top: Option<usize>,
    /// The non-dominated rows of two metrics, smaller better (add :max where larger is better), e.g. acc_wk_max_pp,safety_factor_min:max.
    #[arg(long, value_name = "A,B")]
    pub pareto: Option<String>,
    /// The columns to print, e.g. id,car.load,acc_wk_max_pp (default: a table shows the id, swept keys, scenario, the columns the query names and three headline metrics; csv and json every column).
    #[arg(long, value_name = "A,B,...", value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
    /// table (with units), csv or json.
    #[arg(long, default_value = "table", value_name = "table|csv|json")]
    pub format: String,
    /// Include rows of variants that failed to run (left out by default).
    #[arg(long)]
    pub failed: bool,
}

#[derive(Args)]
pub struct PlotArgs {
    /// A sweep results folder, e.g. results/paper-sweep.
    pub dir: PathBuf,
    /// The swept key whose value colours the points (a colour per value up to 8 values,
    /// else a colour bar); default: the first other swept key the scenario reads.
    #[arg(long = "color-by", value_name = "KEY")]
    pub color_by: Option<String>,
    /// Judge the rows again with this limit too (repeatable; beside the sweep file's [limits] and the built-in EN 81 rope check): summary.json's decisions and the page say the new verdicts.
    #[arg(long = "limit", value_name = "METRIC<=VALUE")]
    pub limits: Vec<String>,
    /// What picks the best passing design when judging again (over the sweep file's objective).
    #[arg(long, value_name = "[min|max] METRIC")]
    pub objective: Option<String>,
}

#[derive(Args)]
pub struct ParamsListArgs {
    #[command(flatten)]
    pub params: ParamArgs,
}

pub fn scenario_arg(s: Option<&str>) -> Result<Option<Scenario>, elevib::Error> {
    s.map(|name| {
        Scenario::parse(name).ok_or_else(|| {
            elevib::error::SimError::UnknownScenario {
                name: name.to_string(),
                valid: Scenario::NAMES.join(", "),
            }
            .into()
        })
    })
    .transpose()
}
