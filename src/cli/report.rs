//! `shaker report WORKFLOW`: the HTML/Markdown report of a built workflow;
//! `shaker report --validate WORKFLOW`: LAMMPS and LIGGGHTS against the native DEM (non-zero
//! exit on failure, naming the failed checks).

use crate::report::validate::{validate, ValidateOptions};
use crate::workflow::Workspace;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Workflow file (TOML).
    pub workflow: PathBuf,
    /// Validate the engines instead: run the lowest-Gamma point with native and LAMMPS and
    /// compare contact-level checks and bulk statistics.
    #[arg(long)]
    pub validate: bool,
    /// With --validate: inject a disagreement (stock LAMMPS walls given E instead of E/(1+nu)).
    #[arg(long, requires = "validate")]
    pub inject_wall_modulus: bool,
    /// With --validate: bulk statistics only, no contact-level audit.
    #[arg(long, requires = "validate")]
    pub skip_audit: bool,
    /// With --validate: inject a disagreement into ENGINE (lammps or liggghts): its contacts
    /// restitute 0.928 instead of 0.9, as LAMMPS's damping tsuji given e without the tsuji
    /// conversion (PITFALLS item 4).
    #[arg(long, requires = "validate", value_name = "ENGINE")]
    pub inject_restitution: Option<String>,
    /// With --validate: no LIGGGHTS run.
    #[arg(long, requires = "validate")]
    pub skip_liggghts: bool,
    /// With --validate: no LAMMPS run (with --skip-liggghts as well: the native run and its
    /// audit only, a record that a later --resume compares with an external engine's).
    #[arg(long, requires = "validate")]
    pub skip_lammps: bool,
    /// With --validate: shaken duration of the validation runs [s] (default: the larger of the
    /// workflow's run.run_time and 0.4 s).
    #[arg(long, requires = "validate")]
    pub run_time: Option<f64>,
    /// With --validate: part of the shaken run dropped before the statistics [s] (default 0.1).
    #[arg(long, requires = "validate")]
    pub warmup: Option<f64>,
    /// With --validate: LAMMPS continues an earlier validation run of the same deck and initial
    /// state from its newest restart (a killed run, or a longer --run-time), the native engine
    /// from its checkpoint (its own run's, or a shorter earlier run's: the longer run bit for
    /// bit); LIGGGHTS starts over.
    #[arg(long, requires = "validate")]
    pub resume: bool,
    /// With --validate, a diagnostic: the native engine's wall torque lever R - C delta instead
    /// of R - delta/2 (C = 0: stock LAMMPS's lever R).
    #[arg(long, requires = "validate", value_name = "C")]
    pub native_wall_lever: Option<f64>,
    /// With --validate, a diagnostic: the native walls with LAMMPS's curved R* for the contact
    /// law (side wall 2 R_c r/(2 R_c - r), cone floor 2 rho r/(2 rho - r) at the contact's
    /// distance rho from the axis) instead of the flat R* = r.
    #[arg(long, requires = "validate")]
    pub native_lammps_wall_curvature: bool,
    /// With --validate, a diagnostic (the model up to DEM 0.2.1): the native blade a flat box
    /// touched with the wall contact law, instead of the decks' plate of fused spheres.
    #[arg(long, requires = "validate")]
    pub native_box_blade: bool,
    /// With --validate, a diagnostic (the model up to DEM 0.2.1): the native cone floor's cap,
    /// ridge and slope each start a fresh contact history, instead of one history carried over
    /// their seams as LAMMPS's cone region.
    #[arg(long, requires = "validate")]
    pub native_per_part_cone_history: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let ws = Workspace::open(&a.workflow)?;
    if a.validate {
        let v = validate(
            &ws.workflow,
            &ws.points,
            &ws.dir,
            &ValidateOptions {
                inject_wall_modulus: a.inject_wall_modulus,
                inject_restitution: match a.inject_restitution.as_deref() {
                    None => None,
                    Some("lammps") => Some(crate::config::EngineKind::Lammps),
                    Some("liggghts") => Some(crate::config::EngineKind::Liggghts),
                    Some(e) => {
                        anyhow::bail!("--inject-restitution {e}: expected lammps or liggghts")
                    }
                },
                skip_audit: a.skip_audit,
                skip_liggghts: a.skip_liggghts,
                skip_lammps: a.skip_lammps,
                run_time: a.run_time,
                warmup: a.warmup,
                resume: a.resume,
                native_diagnostics: crate::engine::native::Diagnostics {
                    lever_overlap: a.native_wall_lever,
                    lammps_curvature: a.native_lammps_wall_curvature,
                    box_blade: a.native_box_blade,
                    per_part_cone_history: a.native_per_part_cone_history,
                },
            },
        )?;
        print!("{}", crate::audit::table(&v.checks));
        if !v.informational.is_empty() {
            println!("\nreported, not gated (stock-build defects the deck does not use or works around):");
            print!("{}", crate::audit::table(&v.informational));
        }
        println!("written: {}, {}", v.markdown.display(), v.json.display());
        let fails = v.failures();
        anyhow::ensure!(
            fails.is_empty(),
            "validation failed: {} of {} checks outside tolerance: {}",
            fails.len(),
            v.checks.len(),
            fails.join(", ")
        );
        return Ok(());
    }
    let t = std::time::Instant::now();
    let r = crate::report::write_report(&ws.report_sources(), &ws.dir)?;
    println!(
        "report of {} point(s) in {:.2} s: {} ({} figures)",
        r.points.len(),
        t.elapsed().as_secs_f64(),
        r.html.display(),
        r.points.iter().map(|p| p.figures.len()).sum::<usize>() + r.sweep_figures.len()
    );
    Ok(())
}
