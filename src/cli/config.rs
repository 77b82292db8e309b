use crate::config;
use std::path::PathBuf;

#[derive(Debug, clap::Subcommand)]
pub enum ConfigCmd {
    /// Validate a workflow file: schema, physics of every sweep point.
    Check {
        /// Workflow TOML file.
        file: PathBuf,
    },
    /// Print the resolved configuration of every point (defaults filled in) with derived values, as TOML.
    Show {
        /// Workflow TOML file.
        file: PathBuf,
        /// Only the point with this id (see `config check`).
        #[arg(long)]
        point: Option<String>,
    },
}

pub fn run(c: ConfigCmd) -> anyhow::Result<()> {
    match c {
        ConfigCmd::Check { file } => {
            let w = config::load(&file)?;
            let points = w.points()?;
            crate::engine::preflight_all(&points)
                .map_err(|e| anyhow::anyhow!("{}: {e:#}", file.display()))?;
            println!("{}: ok, {} point(s)", file.display(), points.len());
            for p in &points {
                let d = p.derived();
                println!(
                    "  {:<28} seed {:>20}  A = {:.4e} m  t_c = {:.3e} s  dt = {:.3e} s ({:.0} steps/contact)",
                    p.id,
                    p.seed,
                    d.amplitude,
                    d.contact_time,
                    d.timestep,
                    d.contact_time / d.timestep
                );
            }
            let base = file.parent().unwrap_or(std::path::Path::new("."));
            for d in &w.workflow.data {
                let path = base.join(&d.path);
                println!(
                    "  data {:<23} {} at Gamma = {} from {}{}",
                    d.name,
                    d.series,
                    d.gamma,
                    path.display(),
                    if path.is_file() { "" } else { " (missing)" }
                );
            }
            Ok(())
        }
        ConfigCmd::Show { file, point } => {
            let w = config::load(&file)?;
            let points = w.points()?;
            if let Some(id) = &point {
                if !points.iter().any(|p| p.id == *id) {
                    let ids: Vec<&str> = points.iter().map(|p| p.id.as_str()).collect();
                    anyhow::bail!(
                        "{}: no point `{id}` (points: {})",
                        file.display(),
                        ids.join(", ")
                    );
                }
            }
            for p in points
                .iter()
                .filter(|p| point.as_ref().is_none_or(|id| *id == p.id))
            {
                println!(
                    "# point {}  (seed {}, config hash {})",
                    p.id,
                    p.seed,
                    p.config_hash()
                );
                println!("{}", p.to_toml());
                let derived = toml::to_string_pretty(&p.derived())?;
                println!("[derived]\n{derived}");
            }
            Ok(())
        }
    }
}
