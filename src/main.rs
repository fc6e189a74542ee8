//! The `elevib` command line: parses arguments, resolves them into a validated plan,
//! calls the library, prints, and maps errors to exit codes (0 ok, 1 failure, 2 bad input).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use elevib::excitation::Scenario;
use elevib::modal::{self, Solver};
use elevib::params::{config, keys};
use elevib::{Model, Params};

#[derive(Parser)]
#[command(
    name = "elevib",
    version,
    about = "Longitudinal vibration of high-speed traction elevators: modes, RK4 response and design sweeps",
    long_about = "elevib models a 1:1 roped traction elevator with compensation ropes (Tian et al., Appl. Sci. 2026, 16, 4957) as substructures: traction machine on rubbers, traction sheave, car frame + cabin, counterweight, tension sheave and lumped hoist / compensation ropes. It computes natural frequencies (threshold Jacobi), forced responses (RK4 on a reduced modal model) under sheave eccentricity, braking torque and rail-joint pulses, and sweeps thousands of variants on the CPU or a GPU.\n\nParameters are `section.key` names (see `elevib params`); every command takes --config FILE.toml and repeatable --set key=value, applied in that order over the built-in `paper` preset."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Parameter sources shared by every command.
#[derive(Args, Clone)]
struct ParamArgs {
    /// TOML file with parameter overrides (same keys as sections, e.g. [car] load = 0.5).
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Override one parameter, e.g. --set car.load=0.5 (repeatable; applied after --config).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

impl ParamArgs {
    fn resolve(&self) -> Result<Params, elevib::Error> {
        Ok(config::resolve(self.config.as_deref(), &self.sets)?)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies and mode shapes (threshold Jacobi on L^-1 K L^-T).
    Modes {
        #[command(flatten)]
        params: ParamArgs,
        /// How many elastic modes to list.
        #[arg(long, default_value_t = 10)]
        count: usize,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Write M.mtx, K.mtx, C.mtx (Matrix Market) and dofs.csv into DIR.
        #[arg(long, value_name = "DIR")]
        export: Option<PathBuf>,
        /// First three frequencies for each segment count, e.g. 3,5,10,20 (the paper's Table 1).
        #[arg(long, value_name = "N,N,...", value_delimiter = ',')]
        convergence: Option<Vec<u32>>,
    },
    /// One forced-response run: metrics of the cabin acceleration and rope stress.
    Simulate {
        #[command(flatten)]
        params: ParamArgs,
        /// eccentric | braking | rail | combined | travel: switches on exactly that excitation
        /// (combined: all three), whatever the `enabled` flags say.
        #[arg(long)]
        scenario: Option<String>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Write a time history CSV (t, cabin_acc, frame_acc, max stress per rope section, inputs).
        #[arg(long, value_name = "FILE.csv")]
        out: Option<PathBuf>,
    },
    /// List every parameter key with its unit, current value and valid range.
    Params {
        #[command(flatten)]
        params: ParamArgs,
    },
}

fn scenario_arg(s: Option<&str>) -> Result<Option<Scenario>, elevib::Error> {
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

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Modes {
            params,
            count,
            json,
            export,
            convergence,
        } => {
            let p = params.resolve()?;
            if let Some(ns) = convergence {
                return cmd_convergence(&p, &ns, json);
            }
            cmd_modes(&p, count, json, export)
        }
        Command::Simulate {
            params,
            scenario,
            json,
            out,
        } => {
            let p = params.resolve()?;
            let scenario = scenario_arg(scenario.as_deref())?;
            cmd_simulate(&p, scenario, json, out)
        }
        Command::Params { params } => {
            let p = params.resolve()?;
            println!("{:<36} {:>14} {:<8} valid", "key", "value", "unit");
            for s in keys::registry() {
                println!(
                    "{:<36} {:>14} {:<8} {}",
                    s.key,
                    s.display(&p),
                    s.unit,
                    s.valid_text()
                );
                println!("    {}", s.doc);
            }
            Ok(())
        }
    }
}

fn cmd_modes(p: &Params, count: usize, json: bool, export: Option<PathBuf>) -> Result<()> {
    let model = Model::new(p)?;
    let modes = modal::solve(&model, Solver::Jacobi).map_err(elevib::Error::from)?;
    let freqs = modes.frequencies_hz();
    let shown = count.min(freqs.len());
    let groups: Vec<(&str, f64)> = (0..shown)
        .map(|j| modal::dominant_group(&model, &modes.shapes.column(j).into_owned()))
        .collect();
    if let Some(dir) = &export {
        elevib::model::export::write_matrices(&model, dir)?;
    }
    if json {
        let obj = serde_json::json!({
            "dofs": model.n(),
            "rigid_modes": 1,
            "rigid_modal_mass_kg": modes.rigid_mass,
            "segments": p.hoistway.segments,
            "jacobi_sweeps": modes.sweeps,
            "frequencies_hz": freqs[..shown],
            "dominant": groups.iter().map(|(g, s)| serde_json::json!({"group": g, "energy_share": s})).collect::<Vec<_>>(),
        });
        println!("{obj}");
    } else {
        println!(
            "{} DOFs, n = {} segments per rope, 1 rigid loop mode (0 Hz, m_eq = {:.1} kg), {} Jacobi sweeps",
            model.n(),
            p.hoistway.segments,
            modes.rigid_mass,
            modes.sweeps
        );
        println!(
            "{:>5} {:>12}  moves most (kinetic energy share)",
            "mode", "f (Hz)"
        );
        for (j, (g, share)) in groups.iter().enumerate() {
            println!(
                "{:>5} {:>12.4}  {} ({:.0} %)",
                j + 1,
                freqs[j],
                g,
                share * 100.0
            );
        }
        if let Some(dir) = export {
            eprintln!("wrote M.mtx, K.mtx, C.mtx, dofs.csv to {}", dir.display());
        }
    }
    Ok(())
}

fn cmd_convergence(p: &Params, ns: &[u32], json: bool) -> Result<()> {
    let table = elevib::modal::convergence(p, ns)?;
    if json {
        let obj = serde_json::json!({
            "segments": ns,
            "frequencies_hz": table,
        });
        println!("{obj}");
    } else {
        println!(
            "{:>4} {:>10} {:>10} {:>10}",
            "n", "f1 (Hz)", "f2 (Hz)", "f3 (Hz)"
        );
        for (n, f) in ns.iter().zip(&table) {
            let cell = |i: usize| f.get(i).map_or("-".to_string(), |x| format!("{x:.4}"));
            println!("{:>4} {:>10} {:>10} {:>10}", n, cell(0), cell(1), cell(2));
        }
    }
    Ok(())
}

fn cmd_simulate(
    p: &Params,
    scenario: Option<Scenario>,
    json: bool,
    out: Option<PathBuf>,
) -> Result<()> {
    let plan = elevib::simulate::with_scenario(p, scenario);
    let prepared = elevib::simulate::Prepared::new(&plan)?;
    let metrics = if let Some(path) = &out {
        let (m, rows) = prepared.run_recorded(plan.sim.output_every as u64);
        elevib::simulate::write_history(path, &rows)?;
        m
    } else {
        prepared.run()
    };
    if json {
        println!(
            "{}",
            serde_json::to_string(&metrics).context("serialising metrics")?
        );
    } else {
        let opt =
            |x: Option<f64>, unit: &str| x.map_or("-".to_string(), |v| format!("{v:.4} {unit}"));
        println!(
            "scenario            {}",
            scenario.map_or("(enabled flags)", |s| s.name())
        );
        println!(
            "dt, steps           {:.3e} s, {}",
            metrics.dt, metrics.steps
        );
        println!("acc_peak            {:.4} m/s^2", metrics.acc_peak);
        println!("acc_pp              {:.4} m/s^2", metrics.acc_pp);
        println!("acc_rms             {:.4} m/s^2", metrics.acc_rms);
        println!("acc_wk_max_pp       {:.4} m/s^2", metrics.acc_wk_max_pp);
        println!("acc_wk_a95_pp       {:.4} m/s^2", metrics.acc_wk_a95_pp);
        println!(
            "dominant_freq_hz    {}",
            opt(metrics.dominant_freq_hz, "Hz")
        );
        println!("vib_duration_s      {}", opt(metrics.vib_duration_s, "s"));
        println!("stress_max_mpa      {:.2} MPa", metrics.stress_max_mpa);
        println!("stress_min_mpa      {:.2} MPa", metrics.stress_min_mpa);
        println!("stress_dyn_pp_mpa   {:.2} MPa", metrics.stress_dyn_pp_mpa);
        println!("safety_factor_min   {:.2}", metrics.safety_factor_min);
        println!(
            "{:<12} {:>10} {:>10} {:>10}",
            "section", "max MPa", "min MPa", "dyn pp"
        );
        for s in &metrics.sections {
            println!(
                "{:<12} {:>10.2} {:>10.2} {:>10.2}",
                s.section.name(),
                s.stress_max_mpa,
                s.stress_min_mpa,
                s.stress_dyn_pp_mpa
            );
        }
        if let Some(path) = out {
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e
                .chain()
                .find_map(|c| c.downcast_ref::<elevib::Error>())
                .map_or(1, |le| le.exit_code());
            ExitCode::from(code)
        }
    }
}
