//! `elevib modes`: natural frequencies and mode shapes, or the convergence table of the
//! first frequencies over segment counts.

use std::path::PathBuf;

use anyhow::Result;

use crate::cli::args::ModesArgs;
use elevib::modal::{self, Solver};
use elevib::{Model, Params};

pub fn run(a: ModesArgs) -> Result<()> {
    let ModesArgs {
        params,
        count,
        json,
        export,
        convergence,
    } = a;
    let p = params.resolve()?;
    if let Some(ns) = convergence {
        return convergence_table(&p, &ns, json);
    }
    modes_table(&p, count, json, export)
}

fn modes_table(p: &Params, count: usize, json: bool, export: Option<PathBuf>) -> Result<()> {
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
        outln!("{obj}");
    } else {
        outln!(
            "{} DOFs, n = {} segments per rope, 1 rigid loop mode (0 Hz, m_eq = {:.1} kg), {} Jacobi sweeps",
            model.n(),
            p.hoistway.segments,
            modes.rigid_mass,
            modes.sweeps
        );
        outln!(
            "{:>5} {:>12}  moves most (kinetic energy share)",
            "mode",
            "f (Hz)"
        );
        for (j, (g, share)) in groups.iter().enumerate() {
            outln!(
                "{:>5} {:>12.4}  {} ({:.0} %)",
                j + 1,
                freqs[j],
                g,
                share * 100.0
            );
        }
        if let Some(dir) = export {
            errln!("wrote M.mtx, K.mtx, C.mtx, dofs.csv to {}", dir.display());
        }
    }
    Ok(())
}

fn convergence_table(p: &Params, ns: &[u32], json: bool) -> Result<()> {
    let table = elevib::modal::convergence(p, ns)?;
    if json {
        let obj = serde_json::json!({
            "segments": ns,
            "frequencies_hz": table,
        });
        outln!("{obj}");
    } else {
        outln!(
            "{:>4} {:>10} {:>10} {:>10}",
            "n",
            "f1 (Hz)",
            "f2 (Hz)",
            "f3 (Hz)"
        );
        for (n, f) in ns.iter().zip(&table) {
            let cell = |i: usize| f.get(i).map_or("-".to_string(), |x| format!("{x:.4}"));
            outln!("{:>4} {:>10} {:>10} {:>10}", n, cell(0), cell(1), cell(2));
        }
    }
    Ok(())
}
