//! `shaker clean`: remove the outputs, stamps and markers of a stage and everything downstream.

use super::plan::{Stage, Workspace};

/// Remove the targets of `from` (and later stages) for every point, and the report.
/// `None` removes the whole workspace's points and report. Returns the paths removed.
pub fn clean(ws: &Workspace, from: Option<Stage>) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut removed = Vec::new();
    let mut rm = |path: std::path::PathBuf| -> anyhow::Result<()> {
        let r = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        match r {
            Ok(()) => removed.push(path),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => anyhow::bail!("cannot remove {}: {e}", path.display()),
        }
        Ok(())
    };
    let Some(from) = from else {
        rm(ws.dir.join("points"))?;
        rm(ws.dir.join("report"))?;
        rm(ws.dir.join(".stamps"))?;
        rm(ws.dir.join(".state"))?;
        return Ok(removed);
    };
    for p in &ws.points {
        let dir = ws.point_dir(p);
        for st in Stage::POINT.into_iter().filter(|s| *s >= from) {
            for out in st.outputs() {
                rm(dir.join(out))?;
            }
            if st == Stage::Run {
                rm(dir.join("run"))?;
            }
            rm(ws.stamp_path(Some(p), st))?;
            rm(ws.state_path(Some(p), st, "failed"))?;
        }
    }
    for out in Stage::Report.outputs() {
        rm(ws.dir.join(out))?;
    }
    rm(ws.stamp_path(None, Stage::Report))?;
    Ok(removed)
}
