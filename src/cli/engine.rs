use crate::audit;
use crate::engine::patched::{self, BuildOptions};
use std::path::PathBuf;

/// `shaker engine ...`: build the patched LAMMPS, audit an engine.
#[derive(Debug, clap::Subcommand)]
pub enum EngineCmd {
    /// Build LAMMPS from Debian's source package with `patches/` applied (cached; skipped when
    /// source and patches are unchanged) and register it as `lammps = "patched"`.
    Build(BuildArgs),
    /// Run the standard audit decks through an engine and report measured vs expected.
    Audit(AuditArgs),
}

#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    /// Build the patched LAMMPS (the only build there is; required for clarity).
    #[arg(long, required = true)]
    pub patched: bool,
    /// Cache directory (default: $SHAKER_CACHE_DIR, $XDG_CACHE_HOME/shaker or ~/.cache/shaker).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Directory of the *.patch files (default: the repository's patches/).
    #[arg(long)]
    pub patches: Option<PathBuf>,
    /// Parallel compile jobs.
    #[arg(long, default_value_t = 2)]
    pub jobs: u32,
    /// Rebuild even when a finished build with the same key exists.
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, clap::Args)]
pub struct AuditArgs {
    /// `lammps` ($SHAKER_LMP or lmp), `patched` (the registered patched build), `liggghts`,
    /// `native`, or a path to a binary.
    #[arg(long, default_value = "lammps")]
    pub engine: String,
    /// Print the checks as JSON (a list of {name, measured, expected, pass, ...}).
    #[arg(long)]
    pub json: bool,
    /// Keep the decks and logs in this directory.
    #[arg(long)]
    pub keep: Option<PathBuf>,
}

pub fn run(c: EngineCmd) -> anyhow::Result<()> {
    match c {
        EngineCmd::Build(a) => {
            let mut o = BuildOptions::default();
            if let Some(c) = a.cache {
                o.cache_root = c;
            }
            if let Some(p) = a.patches {
                o.patches_dir = p;
            }
            o.jobs = a.jobs.max(1);
            o.force = a.force;
            let b = patched::build(&o)?;
            println!(
                "{} patched LAMMPS {} (key {}): {}",
                if b.reused { "cached" } else { "built" },
                b.debian_version,
                b.key,
                b.binary.display()
            );
            println!(
                "select it with `lammps = \"patched\"` under [engines], or SHAKER_LMP={}",
                b.binary.display()
            );
            Ok(())
        }
        EngineCmd::Audit(a) => {
            let target = audit::Target::parse(&a.engine)?;
            let dir = audit::Workdir::new(a.keep.as_deref())?;
            let checks = audit::run(&target, &dir.path)?;
            if a.json {
                println!("{}", serde_json::to_string_pretty(&checks)?);
            } else {
                println!("audit of {}", target.label());
                print!("{}", audit::table(&checks));
            }
            Ok(())
        }
    }
}
