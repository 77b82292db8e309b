use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// HDF5 file to list.
    pub file: PathBuf,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    print!("{}", crate::store::inspect(&a.file)?);
    Ok(())
}
