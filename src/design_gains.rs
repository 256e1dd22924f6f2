//! `compound-sitl design-gains`: the SCAS gains of an aircraft from its LPV model (an LQR per
//! grid node, [`autopilot::design`]), written as a gains TOML file. The built-in gains file is
//! this command's output for the default aircraft.

use crate::cli::DesignGainsArgs;
use crate::{aircraft_arg, lpv};
use anyhow::{Context, Result};
use autopilot::design;
use std::time::Instant;

pub fn run(args: &DesignGainsArgs) -> Result<()> {
    let aircraft = aircraft_arg::load(&args.aircraft.aircraft)?;
    let start = Instant::now();
    let model = lpv::plant_for(&args.aircraft.aircraft, args.lpv.as_deref())?.model;
    let model_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let (gains, refused) = design::design(&model, &aircraft, &design::default_weights())?;
    let design_s = start.elapsed().as_secs_f64();
    for (lost, why) in &refused {
        eprintln!(
            "no re-allocated schedule without {}: {why}",
            sim::controls::Controls::NAMES[*lost]
        );
    }
    let text = gains.to_toml_string();
    std::fs::write(&args.output, &text)
        .with_context(|| format!("writing {}", args.output.display()))?;
    let worst_residual = gains
        .nodes()
        .iter()
        .map(|n| n.care_residual)
        .fold(0.0, f64::max);
    let slowest = gains
        .nodes()
        .iter()
        .map(|n| n.closed_loop_abscissa_per_s)
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "designed {} nodes in {design_s:.3} s (LPV model {model_s:.1} s): worst CARE residual \
         {worst_residual:.2e}, slowest design pole Re λ = {slowest:.4} 1/s",
        gains.nodes().len()
    );
    for r in gains.reallocations() {
        let slowest = r
            .node
            .iter()
            .map(|n| n.closed_loop_abscissa_per_s)
            .fold(f64::NEG_INFINITY, f64::max);
        let worst_residual = r.node.iter().map(|n| n.care_residual).fold(0.0, f64::max);
        let from = r
            .min_airspeed_m_s
            .map_or_else(String::new, |v| format!(" (flown from {v} m/s up)"));
        println!(
            "  re-allocated without {}{from}: worst CARE residual {worst_residual:.2e}, slowest \
             design pole Re λ = {slowest:.4} 1/s",
            r.lost
        );
    }
    eprintln!(
        "wrote the gains ({} bytes) to {}",
        text.len(),
        args.output.display()
    );
    Ok(())
}
